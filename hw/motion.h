#pragma once

// The planned motion the upper computer downloads to the two controllers, and
// the timing law both controllers execute (trapezoidal speed profile along the
// path, with blending at corners).
//
// Frames (engine/geometry/frames.h): W workpiece, M / S robot bases, FM / FS
// flanges, TM / TS tools (probes). A probe's beam axis is its tool frame's +Z,
// pointing from the face into the beam.

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "engine/kinematics/opw.h"

namespace utcell::hw {

using kinematics::Joints;

/// One point of the planned scan, as the cell's planner produced it.
struct PlannedPoint {
  Joints q_master = Joints::Zero();  ///< master controller joints (rad)
  Joints q_slave = Joints::Zero();   ///< slave controller joints (rad)
  int line = -1;                     ///< scan line index (≥ 0 when acquire)
  double u_mm = 0.0;                 ///< surface coordinates of the point
  double v_mm = 0.0;
  bool acquire = false;  ///< part of a scan line (the board triggers there)
};

/// The fixed description of the cell plus the planned points.
struct PlannedMotion {
  std::vector<PlannedPoint> points;
  kinematics::OpwModel master_model;  ///< e.g. kinematics::Rx160()
  kinematics::OpwModel slave_model;   ///< e.g. kinematics::Tx90Xl()
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();    ///< master base
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();    ///< slave base
  Eigen::Isometry3d X_FMTM = Eigen::Isometry3d::Identity();  ///< master tool
  Eigen::Isometry3d X_FSTS = Eigen::Isometry3d::Identity();  ///< slave tool
  double speed_mm_per_s = 50.0;  ///< commanded scan speed of the master TCP
};

/// Motion limits the controllers apply (not in the API; documented defaults).
/// 1000 mm/s² along the path brings the TCP to 50 mm/s in 50 ms over 1.25 mm,
/// well inside what an RX160/TX90XL does, and gentle for a water-coupled
/// probe. Blending: the controller passes a corner on a virtual arc that
/// starts `blend_mm` before it (at most half of each adjacent segment), so the
/// speed through a corner of turn angle θ is √(a · r), r = d / tan(θ/2). The
/// waypoints themselves are still passed exactly (the geometric deviation of a
/// real blend is not emulated).
struct MotionLimits {
  double accel_mm_per_s2 = 1000.0;
  double blend_mm = 1.0;
};

/// A trajectory program as downloaded to one controller. The upper computer
/// gives both controllers the same path parameter and speeds, so that their
/// timing laws are identical and only the start (sync offset) differs.
struct MotionProgram {
  std::vector<Joints> q;     ///< waypoints (rad), ≥ 2
  std::vector<double> s_mm;  ///< path parameter, strictly increasing
  std::vector<double> segment_speed_mm_per_s;  ///< size − 1, each > 0
  std::vector<double> pass_speed_mm_per_s;     ///< per waypoint, ≥ 0
  /// Digital output word per segment (size − 1): the scan line whose points
  /// the segment joins, −1 off a line. The acquisition board's gate.
  std::vector<int> line_output;
  double accel_mm_per_s2 = 1000.0;
};

/// Throws utcell::InvalidArgument(field) for inconsistent sizes, a
/// non-increasing s_mm, non-positive speeds or acceleration, non-finite
/// values.
void ValidateProgram(const MotionProgram& program);

/// The two programs built from a plan, and what building them found.
struct ProgramPair {
  MotionProgram master;
  MotionProgram slave;
  /// Segments whose speed was lowered below the commanded scan speed by a
  /// joint speed limit of either arm.
  int speed_limited_segments = 0;
};

/// The upper computer's post-processing: path parameter = cumulative master
/// TCP chord length in W (a zero-length segment counts as 1 µm so that a pure
/// reorientation still gets time), segment speeds = min(commanded, each
/// joint's max speed of both arms), pass speeds from the blend rule (0 at the
/// ends). Throws utcell::InvalidArgument("points" / "speed_mm_per_s" /
/// "accel_mm_per_s2" / "blend_mm") for < 2 points, non-finite joints or
/// non-positive values, Infeasible("points[i]") for a point outside an arm's
/// joint limits.
ProgramPair BuildPrograms(const PlannedMotion& motion,
                          const MotionLimits& limits = {});

/// Tool poses in W from joints: X_WM·FK(q)·X_FMTM. Never throws.
Eigen::Isometry3d MasterToolPose(const PlannedMotion& motion, const Joints& q);
Eigen::Isometry3d SlaveToolPose(const PlannedMotion& motion, const Joints& q);

/// Where a controller is along its program: segment i (waypoint i → i + 1)
/// and the fraction in [0, 1] along it (by path parameter).
struct ProgramPosition {
  double s_mm = 0.0;
  int segment = 0;
  double fraction = 0.0;
};

/// Time-optimal speed profile along a program under the segment and pass
/// speeds and the acceleration limit: forward/backward passes over the
/// waypoints, then an exact trapezoid (accelerate, cruise, decelerate) inside
/// each segment. Starts and ends at rest. Model only (immutable).
class TimingLaw {
 public:
  TimingLaw() = default;
  /// Throws as ValidateProgram.
  explicit TimingLaw(const MotionProgram& program);

  /// Program duration (s).
  double duration_s() const { return t_.empty() ? 0.0 : t_.back(); }
  /// Time (s) at which waypoint i is reached.
  double TimeAtWaypoint(int i) const { return t_[i]; }
  /// Path parameter at program time tau_s (clamped to [0, duration]).
  double PathAt(double tau_s) const;
  /// Speed (mm/s) at program time tau_s.
  double SpeedAt(double tau_s) const;
  /// Position along the program for a path parameter.
  ProgramPosition PositionAtPath(double s_mm) const;
  /// Joints at a path parameter: linear between waypoints.
  Joints JointsAtPath(const MotionProgram& program, double s_mm) const;

 private:
  struct Segment {
    double t0 = 0, s0 = 0, length = 0, va = 0, vp = 0, t1 = 0, tc = 0, t3 = 0;
    double d1 = 0, dc = 0;
  };
  int SegmentAtTime(double tau_s) const;
  double accel_ = 1.0;
  std::vector<double> s_;
  std::vector<double> t_;
  std::vector<Segment> seg_;
};

}  // namespace utcell::hw
