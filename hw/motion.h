#pragma once

// The planned motion the upper computer downloads to the two controllers, and
// the timing law both controllers execute (trapezoidal speed profile along the
// path, with blending at corners).
//
// Frames (engine/geometry/frames.h): W workpiece, M / S robot bases, FM / FS
// flanges, TM / TS tools (probes), R the positioner's rotary-axis frame. A
// probe's beam axis is its tool frame's +Z, pointing from the face into the
// beam.
//
// The positioner. Everything here is expressed in W, the part frame, because
// the part is what is inspected: the board's increment is path length
// relative to the part, records carry probe poses on the part. When a
// positioner turns the part during the scan (a tube on its rotary axis), the
// robot bases move in W. The positioner is then the master controller's
// external (7th) axis, as a Stäubli CS8 drives one: the master program carries
// the axis angle per waypoint, interpolated along the path parameter like the
// joints, and the master's encoders read it. With the cell's convention
// X_CW(θ) = X_CA·Rz(θ)·X_AW (engine/cell/cell.h), the bases in W are
//   X_WB(θ) = X_WA·Rz(−θ)·X_WA⁻¹·X_WB(0),   B = M or S,  X_WA = X_AW⁻¹,
// i.e. turning the part by +θ about the axis turns the (fixed) robots by −θ
// as seen from the part. X_WA is the axis frame A carried by the part (its
// pose in W does not depend on θ).

#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/kinematics/opw.h"

namespace utcell::hw {

using kinematics::Joints;

/// One point of the planned scan, as the cell's planner produced it.
struct PlannedPoint {
  Joints q_master = Joints::Zero();  ///< master controller joints (rad)
  Joints q_slave = Joints::Zero();   ///< slave controller joints (rad)
  double u_mm = 0.0;                 ///< surface coordinates of the point
  double v_mm = 0.0;
  /// Positioner angle θ (rad); 0 unless PlannedMotion::positioner is set.
  double positioner_rad = 0.0;
  int line = -1;         ///< scan line index (≥ 0 when acquire)
  bool acquire = false;  ///< part of a scan line (the board triggers there)
  /// A point of the plan, where a record is expected when it acquires (a
  /// raster's points all are); false for the setpoints an executed program
  /// adds between them (hw/program_execution.h).
  bool plan_point = true;
  /// The records expected at a plan point of a timed source (more than one
  /// where an executed program's own points put several of the board's
  /// increments within one setpoint: hw/program_execution.h).
  std::uint8_t expected_records = 1;
};

/// What a record is tagged with at a plan point: its surface coordinates and
/// scan line. The acquisition keeps this much of each point once the
/// programs hold the joints (PlannedPoint is five times larger).
struct SurfaceWaypoint {
  double u_mm = 0.0;
  double v_mm = 0.0;
  int line = -1;
};

/// The planned (u, v, line) a fraction f ∈ [0, 1] of the way from a to b:
/// (u, v) linear, the line a's until b is reached. Never throws.
inline SurfaceWaypoint SurfaceBetween(const SurfaceWaypoint& a,
                                      const SurfaceWaypoint& b, double f) {
  return {a.u_mm + f * (b.u_mm - a.u_mm), a.v_mm + f * (b.v_mm - a.v_mm),
          f < 1.0 ? a.line : b.line};
}

/// A positioner that turns the part during the scan: the master controller's
/// external axis.
struct PositionerAxis {
  /// The rotary-axis frame in W; its z is the rotation axis (right-handed:
  /// +θ turns the part counter-clockwise about +z_R as seen in the cell).
  Eigen::Isometry3d X_WA = Eigen::Isometry3d::Identity();
  double min_rad = -2.0 * 3.14159265358979323846;  ///< axis limits
  double max_rad = 2.0 * 3.14159265358979323846;
  double max_speed_rad_per_s = 0.5 * 3.14159265358979323846;  ///< 90°/s
};

/// Throws utcell::InvalidArgument("positioner.<member>") for a non-finite or
/// non-rigid X_WA, min_rad ≥ max_rad, a non-positive or non-finite speed.
void ValidatePositionerAxis(const PositionerAxis& axis);

/// The fixed description of the cell plus the planned points.
struct PlannedMotion {
  std::vector<PlannedPoint> points;
  kinematics::OpwModel master_model;  ///< e.g. kinematics::Rx160()
  kinematics::OpwModel slave_model;   ///< e.g. kinematics::Tx90Xl()
  /// Robot bases in W at positioner angle 0 (the bases, when there is no
  /// positioner axis: a fixed positioner angle is folded in here).
  Eigen::Isometry3d X_WM = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_FMTM = Eigen::Isometry3d::Identity();  ///< master tool
  Eigen::Isometry3d X_FSTS = Eigen::Isometry3d::Identity();  ///< slave tool
  /// Commanded scan speed of the master TCP relative to the part (in W).
  double speed_mm_per_s = 50.0;
  /// The positioner as the master's external axis; nullopt: the part is
  /// fixed relative to the bases and every PlannedPoint::positioner_rad is 0.
  std::optional<PositionerAxis> positioner;
};

/// X_WB(θ)·X_WB(0)⁻¹ = X_WA·Rz(−θ)·X_WA⁻¹: how the positioner at θ (rad)
/// moves anything fixed in the cell, as seen in W. Identity without an axis.
/// Never throws.
Eigen::Isometry3d PositionerMotion(const std::optional<PositionerAxis>& axis,
                                   double positioner_rad);
/// The robot bases in W at positioner angle θ (rad); X_WM / X_WS when the
/// motion has no positioner axis (the angle is then ignored). Never throws.
Eigen::Isometry3d MasterBase(const PlannedMotion& motion,
                             double positioner_rad);
Eigen::Isometry3d SlaveBase(const PlannedMotion& motion, double positioner_rad);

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
  /// The external axis (the positioner) per waypoint (rad), interpolated
  /// along s_mm like the joints; empty: the controller drives no external
  /// axis.
  std::vector<double> external_rad;
  double accel_mm_per_s2 = 1000.0;
};

/// Throws utcell::InvalidArgument(field) for inconsistent sizes (external_rad
/// empty or one per waypoint), a non-increasing s_mm, non-positive speeds or
/// acceleration, non-finite values.
void ValidateProgram(const MotionProgram& program);

/// The two programs built from a plan, and what building them found.
struct ProgramPair {
  MotionProgram master;
  MotionProgram slave;
  /// Segments whose speed was lowered below the commanded scan speed by a
  /// joint speed limit of either arm or by the positioner axis' speed.
  int speed_limited_segments = 0;
};

/// The upper computer's post-processing: path parameter = cumulative master
/// TCP chord length in W, i.e. relative to the part, positioner included (a
/// zero-length segment counts as 1 µm so that a pure reorientation still gets
/// time), segment speeds = min(commanded, each joint's max speed of both arms,
/// the positioner axis' max speed), pass speeds from the blend rule (0 at the
/// ends). The master program carries the positioner angles as its external
/// axis (MotionProgram::external_rad); the slave program has none. Throws
/// utcell::InvalidArgument("points" / "speed_mm_per_s" / "accel_mm_per_s2" /
/// "blend_mm") for < 2 points, non-finite joints or non-positive values,
/// InvalidArgument("positioner.<member>") as ValidatePositionerAxis,
/// InvalidArgument("points[i].positioner_rad") for a non-finite angle or a
/// non-zero one without an axis, Infeasible("points[i]") for a point outside
/// an arm's joint limits or the axis limits.
ProgramPair BuildPrograms(const PlannedMotion& motion,
                          const MotionLimits& limits = {});

/// The rules BuildPrograms applies per point and per segment, for a caller
/// that builds the programs a window at a time (hw/streamed_program.h): the
/// same functions, so the same bits.
///
/// Throws as BuildPrograms for the motion's own members (speed, models,
/// positioner axis) and the limits; never reads the points.
void CheckProgramInputs(const PlannedMotion& motion,
                        const MotionLimits& limits);
/// Throws as BuildPrograms for point i ("points[i]" ...).
void CheckPlannedPoint(const PlannedMotion& motion, std::size_t i,
                       const PlannedPoint& point);
/// The master TCP in W at a point (what the path parameter measures).
Eigen::Vector3d MasterTcp(const PlannedMotion& motion,
                          const PlannedPoint& point);
/// A segment's length in the path parameter: the TCP chord, at least 1 µm.
double SegmentLengthMm(const Eigen::Vector3d& tcp_a,
                       const Eigen::Vector3d& tcp_b);
/// The highest speed (mm/s) the joints of both arms and the positioner axis
/// allow on a segment of `length_mm` from a to b (+∞ when nothing moves).
double SegmentJointSpeedLimit(const PlannedMotion& motion,
                              const PlannedPoint& a, const PlannedPoint& b,
                              double length_mm);
/// The digital output word of the segment from a to b: its scan line, or −1.
int SegmentLineOutput(const PlannedPoint& a, const PlannedPoint& b);
/// The blend rule's speed through an inner waypoint at `tcp` between
/// segments of lengths `length_in` / `length_out` (at most `speed`).
double CornerPassSpeed(const Eigen::Vector3d& tcp_prev,
                       const Eigen::Vector3d& tcp,
                       const Eigen::Vector3d& tcp_next, double length_in,
                       double length_out, double speed,
                       const MotionLimits& limits);
/// A controller's check of one segment of its program: each joint's speed
/// (and the external axis', when `axis` is given) at the segment's speed.
/// Throws utcell::Infeasible("segment_speed_mm_per_s[i]") naming `who`.
void CheckSegmentAxisSpeeds(const std::string& who,
                            const kinematics::OpwModel& model,
                            const PositionerAxis* axis, std::size_t i,
                            const Joints& qa, const Joints& qb, double ext_a,
                            double ext_b, double length_mm,
                            double segment_speed_mm_per_s);

/// The (u, v, line) of each of `motion`'s points, in order. Never throws but
/// bad_alloc.
std::vector<SurfaceWaypoint> SurfaceTrack(const PlannedMotion& motion);

/// Tool poses in W from joints and the positioner angle (rad):
/// MasterBase(θ)·FK(q)·X_FMTM. The angle is ignored without a positioner
/// axis. Never throws.
Eigen::Isometry3d MasterToolPose(const PlannedMotion& motion, const Joints& q,
                                 double positioner_rad);
Eigen::Isometry3d SlaveToolPose(const PlannedMotion& motion, const Joints& q,
                                double positioner_rad);

/// std::upper_bound over the sorted `x`, as an index (the first element above
/// v; x.size() when none is), looked for at `hint` and hint + 1 first, then by
/// binary search: O(1) for the forward-moving queries of an acquisition. Any
/// hint gives the same result. Never throws.
std::size_t UpperBoundFrom(std::span<const double> x, double v,
                           std::size_t hint);

/// Where a controller is along its program: segment i (waypoint i → i + 1)
/// and the fraction in [0, 1] along it (by path parameter).
struct ProgramPosition {
  double s_mm = 0.0;
  int segment = 0;
  double fraction = 0.0;
};

/// The timing law's arithmetic, one waypoint or segment at a time: what
/// TimingLaw computes over a whole program and the streamed programs over a
/// window (hw/streamed_program.h), in the same expressions.
namespace timing {
/// The speed reachable at the end of ds_mm from speed v (accelerating).
inline double Reach(double v, double ds_mm, double accel) {
  return std::sqrt(v * v + 2.0 * accel * ds_mm);
}
/// A segment's plateau speed from its end speeds and its commanded speed.
inline double Plateau(double va, double vb, double commanded, double length_mm,
                      double accel) {
  const double vp = std::min(
      commanded, std::sqrt(accel * length_mm + 0.5 * (va * va + vb * vb)));
  return std::max({vp, va, vb});
}
/// A segment's phases: speeds at its start and plateau, durations and
/// lengths of its acceleration, cruise and deceleration.
struct Phases {
  double va = 0, vp = 0, t1 = 0, tc = 0, t3 = 0;
  double d1 = 0, dc = 0;
};
/// The time a segment ends at, from the time it starts at.
inline double EndTime(double t_start, const Phases& g) {
  return t_start + g.t1 + g.tc + g.t3;
}
inline Phases PhasesOf(double va, double vb, double vp, double length_mm,
                       double accel) {
  Phases g;
  g.va = va;
  g.vp = vp;
  g.d1 = (vp * vp - va * va) / (2.0 * accel);
  const double d3 = (vp * vp - vb * vb) / (2.0 * accel);
  g.dc = std::max(0.0, length_mm - g.d1 - d3);
  g.t1 = (vp - va) / accel;
  g.tc = g.dc / vp;
  g.t3 = (vp - vb) / accel;
  return g;
}
/// Path travelled (mm) x_s into a segment of `length_mm`.
inline double PathInto(const Phases& g, double x, double length_mm,
                       double accel) {
  double ds;
  if (x < g.t1) {
    ds = g.va * x + 0.5 * accel * x * x;
  } else if ((x -= g.t1) < g.tc) {
    ds = g.d1 + g.vp * x;
  } else {
    x = std::min(x - g.tc, g.t3);
    ds = g.d1 + g.dc + g.vp * x - 0.5 * accel * x * x;
  }
  return std::min(ds, length_mm);
}
/// Speed (mm/s) x_s into a segment.
inline double SpeedInto(const Phases& g, double x, double accel) {
  if (x < g.t1) return g.va + accel * x;
  if ((x -= g.t1) < g.tc) return g.vp;
  return std::max(0.0, g.vp - accel * (x - g.tc));
}
}  // namespace timing

/// Time-optimal speed profile along a program under the segment and pass
/// speeds and the acceleration limit: forward/backward passes over the
/// waypoints, then an exact trapezoid (accelerate, cruise, decelerate) inside
/// each segment. Starts and ends at rest. Model only (immutable): the
/// lookups remember the last segment found (relaxed atomics, so concurrent
/// readers stay correct), which makes the monotone queries of an acquisition
/// O(1) instead of a binary search over every waypoint. A copy shares the
/// profile (no per-waypoint copy) and has hints of its own, so two
/// controllers that run programs of the same path parameter and speeds (a
/// ProgramPair) hold one profile and each its own position in it.
class TimingLaw {
 public:
  TimingLaw() = default;
  /// Throws as ValidateProgram.
  explicit TimingLaw(const MotionProgram& program);
  // Copies share the profile. Declared so that a move copies too: a
  // moved-from law keeps its profile instead of a null one.
  TimingLaw(const TimingLaw&) = default;
  TimingLaw& operator=(const TimingLaw&) = default;

  /// Program duration (s).
  double duration_s() const { return d_->t.empty() ? 0.0 : d_->t.back(); }
  /// Time (s) at which waypoint i is reached.
  double TimeAtWaypoint(int i) const { return d_->t[i]; }
  /// Waypoints of the program it was built from (0 for a default one).
  std::size_t waypoints() const { return d_->s.size(); }
  /// Whether `other` is a copy of this law (the same profile).
  bool SharesProfileWith(const TimingLaw& other) const {
    return d_ == other.d_;
  }
  /// Whether the law has `program`'s waypoints, path parameter and
  /// acceleration (its speeds are not kept, so not compared). O(waypoints).
  bool HasPathOf(const MotionProgram& program) const {
    return d_->accel == program.accel_mm_per_s2 && d_->s == program.s_mm;
  }
  /// Path parameter at program time tau_s (clamped to [0, duration]).
  double PathAt(double tau_s) const;
  /// Speed (mm/s) at program time tau_s.
  double SpeedAt(double tau_s) const;
  /// Position along the program for a path parameter.
  ProgramPosition PositionAtPath(double s_mm) const;
  /// Joints at a path parameter: linear between waypoints.
  Joints JointsAtPath(const MotionProgram& program, double s_mm) const;
  /// External axis at a path parameter (rad): linear between waypoints; 0
  /// for a program without an external axis.
  double ExternalAtPath(const MotionProgram& program, double s_mm) const;

 private:
  // The index last found: a copy starts from 0, an assigned law keeps its
  // own (any index is a valid place to start looking).
  struct Hint {
    mutable std::atomic<int> index{0};
    Hint() = default;
    Hint(const Hint&) {}
    Hint& operator=(const Hint&) { return *this; }
  };
  int SegmentAtTime(double tau_s) const;
  int SegmentAtPath(double s_mm) const;
  // The profile: per waypoint the path parameter, the time and the speed
  // it is passed at; per segment its plateau speed (SegmentOf gives the
  // rest).
  struct Data {
    double accel = 1.0;
    std::vector<double> s;
    std::vector<double> t;
    std::vector<double> v;
    std::vector<double> vp;
  };
  // Segment i's phases, from its end speeds and plateau.
  static timing::Phases SegmentOf(const Data& d, std::size_t i);
  static const std::shared_ptr<const Data>& Empty();
  std::shared_ptr<const Data> d_ = Empty();
  Hint time_hint_;
  Hint path_hint_;
};

}  // namespace utcell::hw
