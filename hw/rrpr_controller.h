#pragma once

// The RRPR pipe-weld manipulator of seed 001 (engine/kinematics/rrpr.h) as an
// emulated 4-axis controller, and the position-triggered board on its
// executed path: the chain the Stäubli scans run through (hw/motion.h,
// hw/emulated_controller.h, hw/emulated_board.h), for the weld inspection.
//
// Program: the plan's joints as waypoints, the path parameter the cumulative
// chord of the probe point (FK, in the manipulator base B) through them, so
// that along a sweep it measures arc length as the plan's sampling grid does
// (points N apart along the sweep curve; chord and arc differ by N²κ²/24
// relative). The time law is hw::TimingLaw (trapezoid along the path,
// forward/backward passes over the waypoints' pass speeds), under:
//  - segment speed = min(commanded, each joint's max speed · L / |Δq_j|);
//  - path acceleration = min(commanded, ½ · each joint's max acceleration ·
//    L / |Δq_j| over every segment): inside a segment q̈_j = (Δq_j / L)·s̈;
//  - pass speed at a waypoint = min(adjacent segment speeds, ½ · a_max_j ·
//    cycle / |Δq_j/L (out) − Δq_j/L (in)|): the joint velocity turns there
//    within one cycle, which the other half of the acceleration budget pays.
// Joints are linear in the path parameter between waypoints (setpoints at
// the cycle, each cycle's setpoint the law's at k·cycle).
//
// Joint speed and acceleration limits: seed 001 gives none (it gives the
// kinematics, the singular varieties and the trajectories only).
// DefaultRrprAxisLimits are this emulator's documented assumptions for a
// manipulator of the seed's size (the default design's a1 = 420 mm): see
// there.

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/kinematics/rrpr.h"
#include "hw/motion.h"

namespace utcell::hw {

using kinematics::RrprJoints;
using kinematics::RrprModel;
using kinematics::RrprTask;

/// Per joint [θ1 rad, θ2 rad, d3 mm, θ4 rad] per s and per s².
struct RrprAxisLimits {
  RrprJoints max_speed = RrprJoints::Zero();
  RrprJoints max_accel = RrprJoints::Zero();
};

/// θ1 0.5 rad/s (about 210 mm/s at the default ρ of 420 mm), θ2 and θ4
/// 1.5 rad/s, d3 250 mm/s; accelerations θ1 2 rad/s², θ2 and θ4 8 rad/s²,
/// d3 1500 mm/s². Assumptions (seed 001 has no drive data), chosen so that
/// no segment of the seed's meander at 50 mm/s is speed-limited; its pass
/// speeds and path acceleration (217 mm/s² of the commanded 500) are lowered
/// by the acceleration rule. Never throws.
RrprAxisLimits DefaultRrprAxisLimits();

struct RrprControllerSettings {
  double cycle_s = 0.004;  ///< the cell's interpolation cycle
  /// min(|ρ|, |d3|) (mm) below which a cycle is flagged as near-singular.
  double singularity_margin_mm = 20.0;
};

/// A program as downloaded: the waypoints and the timing the law runs on.
struct RrprProgram {
  /// The path: MotionProgram's joints hold the RRPR joints in their first
  /// four entries (the last two 0), so that TimingLaw::JointsAtPath
  /// interpolates them.
  MotionProgram path;
  /// Per input point, its waypoint (repeated points share one).
  std::vector<int> waypoint_of_point;
  /// Segments whose speed a joint speed limit lowered below the commanded.
  int speed_limited_segments = 0;
};

/// Builds the program from the plan's joints. Throws
/// utcell::InvalidArgument("points" / "speed_mm_per_s" / "accel_mm_per_s2" /
/// "limits" / "cycle_s") for fewer than 2 points, non-finite joints or
/// non-positive values, and utcell::Infeasible("points[i]") naming the
/// first point outside the model's joint limits, the joint and its value.
RrprProgram BuildRrprProgram(const RrprModel& model,
                             const RrprAxisLimits& limits,
                             std::span<const RrprJoints> points,
                             double speed_mm_per_s, double accel_mm_per_s2,
                             const RrprControllerSettings& settings = {});

/// One control cycle: setpoint time, path parameter, joints and the probe
/// pose by FK.
struct RrprCycle {
  double t_s = 0.0;
  double s_mm = 0.0;
  RrprJoints q = RrprJoints::Zero();
  RrprTask x = RrprTask::Zero();
};

/// What executing a program reports.
struct RrprExecution {
  std::vector<RrprCycle> cycles;  ///< k·cycle for k = 0 … until at rest
  double cycle_s = 0.0;
  double duration_s = 0.0;  ///< the time law's
  /// Largest distance of the executed probe point from the planned chord
  /// between the same two waypoints at the same path parameter (mm).
  double max_tracking_error_mm = 0.0;
  /// Largest |Δq_j| / cycle and |second difference| / cycle² seen, per joint.
  RrprJoints max_speed = RrprJoints::Zero();
  RrprJoints max_accel = RrprJoints::Zero();
  /// Cycles above a joint's speed or acceleration limit (relative 1e-9).
  int speed_violations = 0;
  int accel_violations = 0;
  /// min(|ρ|, |d3|) over the executed cycles and the first cycle of it;
  /// cycles below the settings' margin.
  double min_singularity_mm = 0.0;
  int min_singularity_cycle = 0;
  int near_singular_cycles = 0;
};

/// Runs the program at the cycle. Throws utcell::Infeasible("cycles[k]")
/// when an executed setpoint leaves the joint limits (cannot happen for a
/// program BuildRrprProgram accepted: the joints are convex combinations of
/// two accepted waypoints). Deterministic: a pure function of its inputs.
RrprExecution ExecuteRrprProgram(const RrprModel& model,
                                 const RrprAxisLimits& limits,
                                 const RrprProgram& program,
                                 const RrprControllerSettings& settings = {});

/// One trigger of the board: the plan point it was placed at, when and
/// where the executed path crossed it (interpolated within the cycle), and
/// whether the pulser fired.
struct RrprTrigger {
  int point = 0;
  double t_s = 0.0;
  double s_mm = 0.0;
  RrprJoints q = RrprJoints::Zero();
  RrprTask x = RrprTask::Zero();
  bool fired = false;
};

struct RrprTriggers {
  std::vector<RrprTrigger> triggers;  ///< in the order of `points`
  int missed = 0;  ///< crossings sooner than 1/PRF after the last pulse
};

/// The position-triggered board on the executed path: trigger positions are
/// the path parameter of the given plan points (strictly increasing along
/// the program), each fires when the executed path parameter reaches it,
/// at the time and joints interpolated linearly between the two cycle
/// setpoints around the crossing. Joints are linear in s within a segment,
/// so the interpolation is exact there; across a waypoint it is off by at
/// most Δs_cycle/4 · |Δq/L (out) − Δq/L (in)| per joint. A crossing sooner
/// than 1/prf_hz after the last pulse is missed (counted, not fired).
/// Throws utcell::InvalidArgument("points" / "prf_hz") for points out of
/// range or not increasing, a non-positive PRF.
RrprTriggers TriggerOnPath(const RrprModel& model, const RrprProgram& program,
                           const RrprExecution& execution,
                           std::span<const int> points, double prf_hz);

}  // namespace utcell::hw
