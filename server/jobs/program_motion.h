#pragma once

// A scan job's arms moved by uploaded VAL3 programs ("motion": {"type":
// "val3", "program_id"}, docs/programs.md): the programs are read again from
// their stored zip, each move's joints solved as the controller resolves
// its point (programs::JointTargets), and the raster's paired points take
// those joints, once the programs are found to hold the raster's points:
// as many, the master gating the raster's lines, and each arm's flange
// where the pairing puts it (the probes coaxial at the water paths) within
// kProgramPoseToleranceMm / kProgramPoseToleranceDeg. The cell's checks,
// trajectory.bin and the acquisition then run on the programs' joints.

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"
#include "engine/kinematics/opw.h"
#include "storage/database.h"

namespace utcell::jobs {

inline constexpr double kProgramPoseToleranceMm = 0.05;
inline constexpr double kProgramPoseToleranceDeg = 0.05;

class ProgramMotion {
 public:
  /// Reads the stored programs `program_id` for the arms of `cell`. Throws
  /// StageError("planning") naming the file, line and point: programs gone,
  /// refused by the reader, the arms disagreeing (programs::ComparePaths),
  /// a point no IK branch of its configuration reaches.
  ProgramMotion(storage::Database& db, const std::string& program_id,
                const cell::CellModel& cell);

  /// The plan's points and which acquire (the raster's triggers): the
  /// programs hold as many points and the master gates exactly those.
  /// Throws StageError("planning") naming the first point that differs.
  void CheckPlan(const std::vector<bool>& triggers) const;

  /// Points first, first + 1, … of `block` (paired and solved) take the
  /// programs' joints. Throws StageError("cell") naming the first point
  /// whose flange is not the pairing's within the tolerance, or reached by
  /// a movel whose straight line (VAL3's: the TCP linear in Cartesian
  /// space) the controllers' path (the joints linear between points) leaves
  /// by more than kProgramPoseToleranceMm halfway.
  void Apply(std::span<cell::PairedPoint> block, std::size_t first) const;

  std::size_t points() const { return q_[0].size(); }
  /// The most a movel's straight line and the joints' path were apart
  /// halfway, over the points applied so far (mm).
  double max_movel_off_mm() const { return max_movel_off_mm_; }

 private:
  std::string Where(int arm, std::size_t i) const;

  const cell::CellModel& cell_;
  std::vector<kinematics::Joints> q_[2];
  std::vector<bool> on_line_;  // the master's gate per point
  struct Place {
    std::uint16_t file = 0;
    std::uint32_t line = 0;
  };
  std::vector<Place> where_[2];
  std::vector<std::string> files_[2];
  // Per point: reached by movel, and the tool (X_flange_tcp) of its move.
  std::vector<bool> linear_[2];
  std::vector<std::uint16_t> tool_of_[2];
  std::vector<Eigen::Isometry3d> tools_[2];
  mutable double max_movel_off_mm_ = 0;
};

}  // namespace utcell::jobs
