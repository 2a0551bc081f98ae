#pragma once

// Robot programs executed as a Stäubli controller executes VAL3 motion
// (docs/programs.md, "Scans from uploaded programs"): each arm's setpoints at
// the controllers' cycle computed from its moves, the two arms co-run through
// their handshakes, and the result a timed program (a time per waypoint, no
// timing law) that the emulated controllers stream (ExecutedPointSource:
// hw/streamed_program.h's PointSource with times).
//
// The VAL3 facts relied on (Stäubli's VAL3 reference manual, "Motion
// control"; the names are the mdesc fields):
// - movel moves the TCP on the straight line from where the previous move
//   ends to its target; the orientation turns from the start's to the
//   target's about one axis at a rate proportional to the position's
//   progress (here: slerp by the fraction of the line travelled);
// - movej moves the joints, all arriving together (here: linear in joint
//   space, one trapezoid for all joints);
// - a move's speed is bounded by its mdesc: tvel (TCP translation, mm/s),
//   rvel (TCP rotation, deg/s), and vel, accel, decel as percentages of the
//   arm's nominal joint speed, acceleration and deceleration. Here accel and
//   decel scale the cell's nominal TCP acceleration (MotionLimits: 1000
//   mm/s²) for movel and a nominal joint acceleration (twice a joint's
//   maximum speed per second) for movej; vel scales the joint speeds of
//   movej (a movel's joint speeds are checked, not limited: a program that
//   would need more fails where it does);
// - blending: the mdesc of the move being left gives it; with blend off, a
//   waitEndMove, or a wait (the handshake) after the move, the arm stops at
//   its target; otherwise it leaves the line `leave` mm before the target
//   and joins the next one `reach` mm after it (each at most half its line).
//   The blend here is the quadratic Bézier through the leave point, the
//   target and the reach point (its deviation at the corner is
//   leave·sin(θ/2)/2 for leave = reach and a turn θ); a joint blend is
//   emulated as the Cartesian one. Two collinear lines are joined without a
//   blend curve (the path is the line); a corner without blend distance
//   stops.
// - a wait for an input blocks the interpreter, not the arm; both programs
//   wait for each other's output at the handshake, so the arm that arrives
//   first holds until the other arrives (no I/O latency here: the
//   emulation's sync offset adds the controllers' skew).
//
// Every setpoint is solved by the arm's IK on the branch whose
// configuration is its move's target's (kinematics::ConfigurationOf),
// nearest the previous setpoint (no wrist hold: the pose is exact).

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "engine/kinematics/opw.h"
#include "hw/streamed_program.h"

namespace utcell::hw {

enum class BlendKind : std::uint8_t { kOff, kJoint, kCartesian };

/// A move's motion descriptor (VAL3's mdesc), in fractions and SI-ish units.
struct MoveDescriptor {
  double accel = 1.0, vel = 1.0, decel = 1.0;  ///< of nominal (1 = 100 %)
  double tvel_mm_per_s = 50.0;
  double rvel_deg_per_s = 90.0;
  BlendKind blend = BlendKind::kOff;
  double leave_mm = 0.0, reach_mm = 0.0;
};

/// One move of an arm's program: its target (the TCP in the arm's base and
/// the joints its configuration names), its tool and its descriptor.
struct ProgramMove {
  bool linear = true;  ///< movel; false: movej
  Eigen::Isometry3d X_BT = Eigen::Isometry3d::Identity();
  kinematics::Joints q = kinematics::Joints::Zero();
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  MoveDescriptor mdesc;
  /// A waitEndMove or a wait follows the move: the arm stops at its target.
  bool stop = false;
};

/// An arm's program: moves[0] is where the arm starts (it is there at t = 0),
/// moves[i] for i ≥ 1 go from target i − 1 to target i. `sync_after`: the
/// targets (sorted) at which the arm waits for the other (the handshake).
struct ArmProgram {
  kinematics::OpwModel model;
  std::vector<ProgramMove> moves;
  std::vector<std::size_t> sync_after;
};

struct ExecutionLimits {
  double cycle_s = 0.004;
  double accel_mm_per_s2 = 1000.0;  ///< nominal TCP acceleration (100 %)
  /// Programs that would run more cycles are refused (a hostile upload's
  /// speeds of nearly 0): 10 M cycles are 11 h at 4 ms, 1.2 GB of setpoints.
  double max_cycles = 10'000'000;
};

/// What a waypoint of the executed programs is to the master.
enum class WaypointKind : std::uint8_t {
  kMoving,     ///< a cycle's setpoint along move `move`
  kTarget,     ///< the master passes (or arrives at) target `move`
  kHold,       ///< a cycle's setpoint while the master holds at `move`
  kDeparture,  ///< the master leaves target `move` after a hold
};

struct ExecutedWaypoint {
  double t_s = 0.0;
  kinematics::Joints q_master = kinematics::Joints::Zero();
  kinematics::Joints q_slave = kinematics::Joints::Zero();
  /// The master's move: from target move − 1 to target move, `fraction` of
  /// the way (by the line's length; 1 at the target, 0 at its start).
  std::uint32_t move = 0;
  double fraction = 1.0;
  WaypointKind kind = WaypointKind::kTarget;
  /// Programs with their own points (`own_points`): the board's triggers
  /// expected at this setpoint (jobs::ProgramMotion::MarkRecords).
  std::uint8_t records = 0;
};

struct ExecutedPrograms {
  std::vector<ExecutedWaypoint> waypoints;  ///< strictly increasing t_s
  double duration_s = 0.0;
  /// The executed TCP's largest distance from its movel's straight line
  /// outside the blends, both arms, at the setpoints and halfway between
  /// them (the joints linear between setpoints, as the servo moves): mm.
  double max_line_off_mm = 0.0;
  /// Handshakes at which an arm held, and the longest hold (s).
  std::size_t holds = 0;
  double max_hold_s = 0.0;
  /// Of the master's arrival at each target (s), in order (target 0: 0).
  std::vector<double> target_time_s;
  /// The programs' own points: the records are expected where `records`
  /// says, not at the targets on a line (ExecutedPointSource).
  bool own_points = false;
};

/// The quadratic Bézier blend from p0 (the leave point) through the corner
/// p1 to p2 (the reach point) at parameter τ ∈ [0, 1]. Never throws.
Eigen::Vector3d BlendPoint(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                           const Eigen::Vector3d& p2, double tau);

/// Both arms' setpoints at limits.cycle_s, and the master's passes of its
/// targets, holds and departures, as one timed program. Throws
/// utcell::InvalidArgument("programs") when the arms have different move
/// counts or handshakes, or fewer than 2 moves, or when they would run more
/// than limits.max_cycles cycles; Infeasible("master" /
/// "slave") naming the move for a setpoint no IK branch of its
/// configuration reaches within the joint limits, non-positive speeds.
ExecutedPrograms ExecutePrograms(const ArmProgram& master,
                                 const ArmProgram& slave,
                                 const ExecutionLimits& limits);

/// The executed programs as the plan points a cell streams: waypoint i's
/// joints, its time (timed()), the positioner angle, (u, v) between the
/// master's targets by the fraction of its move, and the gate: a moving
/// setpoint or a target acquires when the targets on both sides of its
/// segment are points of one line; a hold does not, a departure has its
/// target's. `targets` gives the plan's points (the programs' targets, in
/// order: trajectory.bin); only their (u, v, line, acquire, positioner) are
/// read. Read throws std::out_of_range past the end and what `targets`
/// throws.
class ExecutedPointSource final : public PointSource {
 public:
  ExecutedPointSource(std::shared_ptr<const ExecutedPrograms> programs,
                      std::shared_ptr<PointSource> targets);
  std::size_t size() const override { return programs_->waypoints.size(); }
  void Read(std::size_t first, std::span<PlannedPoint> out) override;
  bool timed() const override { return true; }
  double TimeOf(std::size_t i) const override {
    return programs_->waypoints.at(i).t_s;
  }

 private:
  const PlannedPoint& Target(std::size_t j);
  std::shared_ptr<const ExecutedPrograms> programs_;
  std::shared_ptr<PointSource> targets_;
  std::vector<PlannedPoint> batch_;
  std::size_t batch_first_ = 0;
};

}  // namespace utcell::hw
