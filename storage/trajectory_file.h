#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace utcell::storage {

/// A job's trajectory.bin that is missing, does not decode, or is not the
/// plan it is read for (trajectory_reader.h).
class TrajectoryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A planned trajectory as a job stores it: per point the line, (u, v), the
/// point frame {P_i} in W and, once the cell has planned it, each robot's
/// joints. Every other column of GET /trajectory (X_W_tool, X_base_tool,
/// X_base_flange) follows from these and the fixed transforms in `robots`, so
/// it is computed when served, not stored.
struct StoredTrajectory {
  struct Robot {
    std::string role;   ///< "master" or "slave"
    std::string model;  ///< "RX160", "TX90XL"
    Eigen::Isometry3d X_W_base = Eigen::Isometry3d::Identity();
    Eigen::Isometry3d X_flange_tool = Eigen::Isometry3d::Identity();
    std::vector<std::array<double, 6>> joints_rad;  ///< one per point
    /// The tool in W per point. With a positioner turning the part, the base
    /// moves in W from point to point, so X_W_base alone does not give it.
    std::vector<Eigen::Isometry3d> X_W_tool;
  };
  std::string surface;
  std::vector<int32_t> line;
  std::vector<double> u_mm, v_mm;
  std::vector<Eigen::Isometry3d> X_W_point;
  std::vector<double>
      positioner_rad;  ///< per point; empty without a positioner
  std::vector<Robot> robots;
  nlohmann::json meta =
      nlohmann::json::object();  ///< anything else worth keeping

  size_t size() const { return line.size(); }
};

/// Compact binary form (little-endian doubles, ~200 bytes a point with both
/// robots): magic, the JSON header's length and text, the points, then the
/// optional positioner angles (flagged "positioner" in the header), then per
/// robot its fixed poses, joints and optional tool poses ("tool_poses" in
/// the robot's header entry).
std::string EncodeTrajectory(const StoredTrajectory& t);
/// Throws std::runtime_error when the bytes are not an encoded trajectory.
/// Scan plans stored before the optional sections were flagged (they always
/// carry both) are recognised by their size.
StoredTrajectory DecodeTrajectory(std::string_view bytes);

/// Where the sections of an encoded trajectory lie, for reading a stored one
/// piece by piece (storage::ArtifactReader) instead of decoding it whole.
/// Offsets are in bytes from the start; sections hold one entry per point.
struct TrajectoryLayout {
  static constexpr std::uint64_t kPointBytes = 4 + 16 + 96;  ///< line, u, v, X
  static constexpr std::uint64_t kJointBytes = 6 * 8;
  static constexpr std::uint64_t kPoseBytes = 12 * 8;  ///< top 3 × 4, by rows
  struct Robot {
    std::string role;
    std::string model;
    std::uint64_t fixed_poses_offset = 0;  ///< X_W_base, then X_flange_tool
    std::uint64_t joints_offset = 0;       ///< 6 doubles a point (rad)
    std::optional<std::uint64_t> tool_poses_offset;  ///< X_W_tool a point
  };
  nlohmann::json header;
  std::uint64_t points = 0;
  /// int32 line, double u_mm, v_mm, then the point frame X_W_point.
  std::uint64_t points_offset = 0;
  std::optional<std::uint64_t> positioner_offset;  ///< a double a point (rad)
  std::vector<Robot> robots;
  std::uint64_t end = 0;  ///< where the last section ends
};

/// Reads bytes [offset, offset + out.size()) of an encoded trajectory.
using TrajectoryBytes =
    std::function<void(std::uint64_t offset, std::span<std::byte> out)>;
/// The layout of an encoded trajectory of `size` bytes, from its magic,
/// header and count, read through `read`. Throws std::runtime_error as
/// DecodeTrajectory when they are not a trajectory's or its sections do not
/// fit in `size`.
TrajectoryLayout ReadTrajectoryLayout(std::uint64_t size,
                                      const TrajectoryBytes& read);

}  // namespace utcell::storage
