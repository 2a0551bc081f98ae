#pragma once

// The path a VAL3 application's run takes (val3_reader.h's steps), as a scan
// needs it: its moves in order, the moves at which it synchronises with the
// other arm (waits for an input to rise: the handshake of the exported
// programs) and, for an arm that gates the acquisition board, which moves
// are on a line. And where the two arms' paths disagree.

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "engine/programs/val3_reader.h"

namespace utcell::programs {

struct Val3Path {
  /// The motion steps (movej, movel) in the order the program issues them.
  std::vector<const Val3Step*> moves;
  /// For each wait for an input to rise, the number of moves issued before
  /// it: the arm is at moves[sync_at[k] − 1] (or its start, 0) when it
  /// synchronises.
  std::vector<std::size_t> sync_at;
  /// Per move: on a line. A gate is an output that is high while a move is
  /// issued (the master's dLineStart); a line is the move reached when the
  /// gate rises and the moves issued while it is high. Empty: no gate.
  std::vector<bool> on_line;
  std::size_t lines = 0;  ///< the gate's rises
};

/// The path of `app`'s steps (which it must outlive). Never throws.
Val3Path PathOf(const Val3ReadApplication& app);

/// Where two arms' paths first disagree: the point (the index of the move
/// in the run, 0 its first, the movej of the exported programs)
/// and why, in words that name both robots' files and lines.
struct Val3Disagreement {
  std::size_t point = 0;
  std::string reason;
};

/// The two arms of a scan move together point by point: as many moves, a
/// handshake at the same points, the same motion kind at every point.
/// nullopt when they agree.
std::optional<Val3Disagreement> ComparePaths(const Val3ReadApplication& master,
                                             const Val3Path& master_path,
                                             const Val3ReadApplication& slave,
                                             const Val3Path& slave_path);

}  // namespace utcell::programs
