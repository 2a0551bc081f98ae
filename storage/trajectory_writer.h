#pragma once

// trajectory.bin as a raster scan's planner writes it (storage's trajectory
// format, storage/trajectory_file.h), a block of paired points at a time.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"

namespace utcell::storage {

/// The largest of trajectory.bin's sections per point (the point's line,
/// (u, v) and frame): what ScanTrajectoryEncoder buffers a point of a block.
inline constexpr std::size_t kScanTrajectoryMaxPointBytes =
    sizeof(std::int32_t) + 14 * sizeof(double);
/// trajectory.bin's size for a plan of `points` points (lead points
/// included), with 4 KiB for its JSON header, which is not known before
/// planning: an upper bound unless the header is longer.
std::uint64_t EstimateScanTrajectoryBytes(std::size_t points);

/// The "trajectory.bin" of a planned raster scan, written a block of points
/// at a time into each of its sections: the bytes EncodeTrajectory
/// gives for the plan's StoredTrajectory (per point the line, (u, v), the
/// point frame, the positioner angle; per robot the flange-tool pose, the
/// joints and the tool in W), without a StoredTrajectory or the paired
/// trajectory ever whole.
class ScanTrajectoryEncoder {
 public:
  /// Receives `bytes` for offset `offset` of the file.
  using Sink =
      std::function<void(std::uint64_t offset, std::string_view bytes)>;
  /// A trajectory of `points` points on `surface` of the cell `cell` (its
  /// arms' names and tools), with the stored trajectory's `meta`.
  ScanTrajectoryEncoder(const std::string& surface, const cell::CellModel& cell,
                        const nlohmann::json& meta, std::size_t points);
  /// The file's size (bytes).
  std::uint64_t size() const;
  /// The bytes that do not depend on the points: the header, the point
  /// count, each robot's base and tool poses.
  void WriteFixed(const Sink& sink) const;
  /// Points first, first + 1, ... (`block`, paired and solved, of a
  /// trajectory with `header`'s water paths and rolls) into every section.
  /// Throws std::out_of_range past the trajectory's points, and what the
  /// sink throws.
  void WriteBlock(const cell::DualTrajectory& header, std::size_t first,
                  std::span<const cell::PairedPoint> block, const Sink& sink);

 private:
  std::string head_;
  std::size_t n_;
  Eigen::Isometry3d X_F_T_[2];
  std::string buffer_;  // one section of one block
};

}  // namespace utcell::storage
