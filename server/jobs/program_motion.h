#pragma once

// A scan job's arms moved by uploaded VAL3 programs ("motion": {"type":
// "val3", "program_id"}, docs/programs.md): the programs are read again from
// their stored zip, each move's joints solved as the controller resolves
// its point (programs::JointTargets), and the raster's paired points take
// those joints, once the programs are found to hold the raster's points:
// as many, the master gating the raster's lines, and each arm's flange
// where the pairing puts it (the probes coaxial at the water paths) within
// kProgramPoseToleranceMm / kProgramPoseToleranceDeg. The cell's checks and
// trajectory.bin then run on the programs' joints at their points, and the
// acquisition on the programs executed with VAL3's motion (Execute).

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"
#include "engine/kinematics/opw.h"
#include "engine/parts/surface.h"
#include "hw/program_execution.h"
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
  /// whose flange is not the pairing's within the tolerance.
  void Apply(std::span<cell::PairedPoint> block, std::size_t first) const;

  /// The programs executed with VAL3's motion (hw/program_execution.h):
  /// both arms' setpoints at `cycle_s`, `accel_mm_per_s2` the nominal TCP
  /// acceleration. Throws StageError("cell") for a setpoint out of reach or
  /// outside the joint limits (naming the arm and the point it moves to).
  hw::ExecutedPrograms Execute(double cycle_s, double accel_mm_per_s2) const;

  std::size_t points() const { return q_[0].size(); }
  /// The master's gate per point (on a line).
  const std::vector<bool>& gates() const { return on_line_; }
  /// The gated lines (a line starts where the gate rises).
  std::size_t lines() const { return lines_; }

  /// The programs' own points as the plan's ("motion": {"points":
  /// "program"}): points first, first + 1, … (`out`): the programs' joints
  /// (solved), and the point frame on `surface` where the master's probe
  /// point (its TCP) projects (u, v; Z the outward normal, X the master
  /// tool's x in the tangent plane), its line from the gate (−1 off a
  /// line), the part at `positioner_rad`. Throws StageError("cell") naming
  /// the point, the arm, its file and line for a point on a line whose
  /// probes are not coaxial (CheckCoaxial) or not at `water_path_mm` from
  /// the wall (kProgramPoseToleranceMm).
  void OwnPoints(const parts::Surface& surface, double positioner_rad,
                 double water_path_mm, std::size_t first,
                 std::span<cell::PairedPoint> out) const;

  /// The point of the plan a setpoint `w` of the executed programs is, as
  /// OwnPoints makes one (its joints, the master's probe point projected on
  /// `surface`, the line its move is on); no checks.
  cell::PairedPoint AtSetpoint(const parts::Surface& surface,
                               double positioner_rad,
                               const hw::ExecutedWaypoint& w) const;

  /// The programs' own points: marks in `x` the setpoints at which the
  /// board triggers (ExecutedWaypoint::records: at each gated line's first
  /// setpoint and every `increment_mm` of the master TCP's path after it,
  /// the last within half an increment of its end, as hw/emulated_board.h),
  /// and checks the probes coaxial at every gated setpoint (the part at
  /// `positioner_rad`). Throws StageError("cell") naming the setpoint's
  /// point, the slave, its file and line. Returns the records expected.
  std::uint64_t MarkRecords(hw::ExecutedPrograms& x, double increment_mm,
                            double positioner_rad) const;

 private:
  std::string Where(int arm, std::size_t i) const;
  // The tool of arm `a` at point i in W with the part at `positioner_rad`,
  // at joints q.
  Eigen::Isometry3d ToolInW(int a, std::size_t i, const kinematics::Joints& q,
                            double positioner_rad) const;
  // The point frame where the master's probe at X_WM projects on
  // `surface`, and its (u, v).
  void FrameAt(const parts::Surface& surface, const Eigen::Isometry3d& X_WM,
               cell::ScanPoint* point) const;
  // Throws StageError("cell") when the slave's probe at X_WS is off the
  // master's axis at X_WM (mm) or not facing it (deg) beyond the tolerance.
  void CheckCoaxial(const Eigen::Isometry3d& X_WM,
                    const Eigen::Isometry3d& X_WS, std::size_t point,
                    const std::string& what) const;

  const cell::CellModel& cell_;
  std::vector<kinematics::Joints> q_[2];
  std::vector<bool> on_line_;  // the master's gate per point
  std::vector<int> line_of_;   // the point's line (the gate's rises), or −1
  std::size_t lines_ = 0;
  struct Place {
    std::uint16_t file = 0;
    std::uint32_t line = 0;
  };
  std::vector<Place> where_[2];
  std::vector<std::string> files_[2];
  // Per point: reached by movel, the tool (X_flange_tcp) and the mdesc of
  // its move, whether the arm stops there (a waitEndMove or a wait
  // follows); the points at which it waits for the other (the handshake).
  std::vector<bool> linear_[2];
  std::vector<std::uint16_t> tool_of_[2];
  std::vector<Eigen::Isometry3d> tools_[2];
  std::vector<hw::MoveDescriptor> mdesc_[2];
  std::vector<bool> stop_[2];
  std::vector<std::size_t> sync_[2];
};

}  // namespace utcell::jobs
