#pragma once

// A reader of the VAL3 subset a scan program needs (docs/programs.md, "The
// VAL3 subset read"): the XML of a Stäubli Robotics Suite application (the
// project .pjx, its programs .pgx, its data .dtx, as val3_writer.h writes
// them and as SRS saves them) and the statements of a scan program. The
// reader runs the application's `start` program as the controller's
// interpreter would, without an arm, and records what it asks of the arm and
// of the I/O: the motions (movej, movel) with their point, tool and motion
// descriptor, waitEndMove, the digital outputs it writes and the digital
// inputs it waits for. Anything outside the subset is refused with the file,
// the line and the construct named (Val3Error).
//
// Pure: the caller hands in the files' text (e.g. from a zip); no I/O.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/errors.h"
#include "engine/programs/val3_writer.h"

namespace utcell::programs {

/// What the reader refuses: the file (as the caller named it, e.g.
/// "master/scan.pgx"), the line (1-based, 0 when the file is missing or
/// too large) and the construct ("unknown statement 'delay'", "element
/// <Foo>"). field() is "file:line".
class Val3Error : public InvalidArgument {
 public:
  Val3Error(std::string file, int line, std::string construct,
            const std::string& message);
  const std::string& file() const noexcept { return file_; }
  int line() const noexcept { return line_; }
  const std::string& construct() const noexcept { return construct_; }

 private:
  std::string file_;
  int line_;
  std::string construct_;
};

/// Bounds on what one application may ask for (a hostile upload).
struct Val3Limits {
  std::size_t max_array_size = 5'000'000;  ///< elements of one data array
  std::size_t max_values = 10'000'000;     ///< elements of all data arrays
  std::size_t max_steps = 200'000'000;     ///< statements the run executes
  std::size_t max_motions = 10'000'000;    ///< motions the run records
  int max_call_depth = 32;                 ///< nested `call`
  std::size_t max_programs = 64;           ///< programs in a project
};

/// A pointRx: the TCP pose in its father frame and the arm's configuration.
struct Val3PointRx {
  Val3Pose pose;
  Val3Config config;
};

/// A tool or frame: a pose in its father (flange[0], world[0], a frame).
struct Val3Frame {
  Val3Pose pose;
  std::string father;  ///< e.g. "flange[0]", "world[0]"
};

/// An array of pointRx, all in one father frame (the reader refuses arrays
/// whose points name different fathers).
struct Val3PointArray {
  std::vector<Val3PointRx> points;
  std::string father;  ///< "world[0]" or a frame element, e.g. "fPart[0]"
};

/// A dio: its link and whether it is an input (%I) or an output (%Q).
struct Val3Dio {
  std::string link;
  bool input = false;
};

/// The data of an application (.dtx), by array name.
struct Val3Data {
  std::map<std::string, Val3PointArray> points;
  std::map<std::string, std::vector<std::array<double, 6>>> joints;  ///< deg
  std::map<std::string, std::vector<Val3Frame>> tools;
  std::map<std::string, std::vector<Val3Frame>> frames;
  std::map<std::string, std::vector<Val3Mdesc>> mdescs;
  std::map<std::string, std::vector<Val3Dio>> dios;
  std::map<std::string, std::vector<double>> nums;
  std::map<std::string, std::vector<double>> bools;  ///< 0 or 1
};

/// One thing the `start` program asks for, in the order it asks.
struct Val3Step {
  enum class Kind : std::uint8_t {
    kMoveJ,        ///< joint move to `target` (a pointRx or a jointRx)
    kMoveL,        ///< linear move to `target` (a pointRx)
    kWaitEndMove,  ///< waits until the queued motions have ended
    kSetDio,       ///< writes `value` to the output `dio`
    kWaitDio,      ///< waits until the input `dio` is `value`
  };
  Kind kind = Kind::kWaitEndMove;
  bool value = false;
  bool joint_target = false;  ///< movej to a jointRx (target into `joints`)
  std::string_view array;     ///< the point (or jointRx) array's name
  std::uint32_t index = 0;    ///< the element of `array`
  std::string_view tool;  ///< tool array name (element 0 … see tool_index)
  std::uint32_t tool_index = 0;
  std::string_view mdesc;
  std::uint32_t mdesc_index = 0;
  std::string_view dio;  ///< kSetDio, kWaitDio
  std::uint32_t dio_index = 0;
  std::uint16_t file = 0;  ///< into Val3Application::files
  std::uint32_t line = 0;
};

/// An application as read: its name (the .pjx's), its data, and the steps
/// its `start` program takes. The string_views of the steps point into
/// `data`'s keys (stable: std::map).
struct Val3ReadApplication {
  std::string name;
  Val3Data data;
  std::vector<std::string> files;  ///< the files named in the steps
  std::vector<Val3Step> steps;
  /// Where step `s` is: "master/scan.pgx:27".
  std::string Where(const Val3Step& s) const;
};

/// The files of one application, by the name the project refers to them
/// (relative to its folder: "scan.pgx"). Returns nullopt for a file that is
/// not there.
using Val3FileSource =
    std::function<std::optional<std::string_view>(const std::string& name)>;

/// Reads the application whose project is `project_file` (relative, e.g.
/// "master.pjx"); `prefix` goes before every file name in errors and
/// Where() ("master/"). Throws Val3Error for anything outside the subset,
/// malformed XML, a missing file or data out of `limits`.
Val3ReadApplication ReadVal3Application(const Val3FileSource& files,
                                        const std::string& project_file,
                                        const std::string& prefix = "",
                                        const Val3Limits& limits = {});

/// The data file alone (.dtx text), for tests and the fuzzer. `file` names
/// it in errors.
Val3Data ReadVal3Data(std::string_view text, const std::string& file,
                      const Val3Limits& limits = {});

}  // namespace utcell::programs
