#pragma once

// Feasibility checks of a paired dual-robot path: reach, joint limits with a
// margin, joint speeds at the commanded scan speed, singularity margins,
// orientation jumps between neighbouring points, the positioner's speed, and
// collisions (each arm's links, the extension arm and the probes as capsules,
// against the part, the floor and the other arm). Each failing check is
// reported once, as {check, robot, first_index, count, worst_value, unit,
// limit, message}.
//
// Units in the report: angles in rad, lengths in mm, speed ratios
// dimensionless (1 = the joint's maximum speed); api/ converts to degrees.

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/cell/clearance.h"
#include "engine/cell/pairing.h"
#include "engine/core/parallel.h"

namespace utcell::cell {

struct CheckOptions {
  double speed_mm_per_s = 50;  ///< scan speed along the surface, > 0
  /// Closest allowed approach to a joint limit (rad).
  double joint_limit_margin_rad = 2.0 * 3.14159265358979323846 / 180;
  /// Largest allowed |Δq|/Δt divided by the joint's maximum speed.
  double max_speed_ratio = 1.0;
  double wrist_margin_rad = 5.0 * 3.14159265358979323846 / 180;  ///< |θ5|
  double elbow_margin_rad = 5.0 * 3.14159265358979323846 / 180;  ///< |θ3|
  double shoulder_margin_mm = 100;  ///< wrist centre off the J1 axis
  /// Largest allowed change of any joint between neighbouring points (rad).
  double max_joint_step_rad = 5.0 * 3.14159265358979323846 / 180;
  /// Below this clearance (mm) two solids count as colliding: the capsules
  /// are envelopes within ~10 mm of the real links, plus calibration
  /// (robots.md §2: ~0.3 mm) and path-following errors and a safety gap.
  double min_clearance_mm = 25;
  bool check_collisions = true;
  /// Where the collision checks of a block of points may run at once (the
  /// default: one after the other). The report is the same whatever it is.
  Parallelism parallel;
};

struct Violation {
  std::string check;  ///< reach, joint_limits, joint_speed,
                      ///< singularity_wrist|elbow|shoulder, orientation_jump,
                      ///< positioner_speed, collision_part, collision_robots,
                      ///< collision_self, collision_floor
  std::string robot;  ///< master, slave, both, positioner
  std::size_t first_index = 0;
  std::size_t count = 0;
  double worst_value = 0;
  std::string unit;  ///< rad, mm, ratio
  double limit = 0;
  std::string message;
};

struct RobotStats {
  std::size_t unsolved = 0;
  double min_limit_margin_rad = 1e300;
  double min_wrist_rad = 1e300;
  double min_elbow_rad = 1e300;
  double min_shoulder_mm = 1e300;
  double max_speed_ratio = 0;
  double max_joint_step_rad = 0;
  int max_step_joint = -1;  ///< 0-based joint of max_joint_step_rad
  std::size_t max_step_index = 0;
  double min_part_clearance_mm = 1e300;
};

struct FeasibilityReport {
  std::vector<Violation> violations;
  std::size_t points = 0;
  double min_clearance_mm = 1e300;  ///< over every pair checked
  std::size_t min_clearance_index = 0;
  std::string min_clearance_pair;  ///< e.g. "master.forearm/part"
  RobotStats master;
  RobotStats slave;
  double max_positioner_speed_ratio = 0;
  bool feasible() const { return violations.empty(); }
  /// The violation of `check` (and robot, when not empty), or nullptr.
  const Violation* Find(const std::string& check,
                        const std::string& robot = "") const;
};

/// Runs every check over the path. `clearance_per_point` (optional) receives
/// each point's smallest clearance, which has every point's part clearances
/// computed exactly; without it a capsule's part clearance is carried from
/// point to point as a lower bound where it cannot change the report (the
/// same report, in less time: checks.cc, PartBounds). Throws
/// InvalidArgument("speed_mm_per_s", ...) unless the speed is > 0,
/// InvalidArgument("check_options") for negative margins or non-positive
/// step and speed bounds, InvalidArgument("parallel.width") for a width of 0,
/// and what options.parallel's runner throws.
FeasibilityReport CheckTrajectory(
    const CellModel& cell, const DualTrajectory& trajectory,
    const CheckOptions& options = {},
    std::vector<double>* clearance_per_point = nullptr);

/// CheckTrajectory a block of points at a time, for a path too long to hold
/// paired (PathPairing's blocks): Check takes the blocks in path order, each
/// point once, carrying the previous point (steps, speeds) and the report's
/// accumulators from block to block; Finish gives CheckTrajectory's report of
/// the whole path, whatever the blocks (CheckTrajectory is this class over
/// one block). Holds no per-point array but one block's collisions.
class TrajectoryChecker {
 public:
  /// `header`: the trajectory's water paths and rolls (its points are not
  /// read; PathPairing::header() or the whole trajectory), which must
  /// outlive the checker, as `cell`. Throws as CheckTrajectory for bad
  /// options.
  TrajectoryChecker(const CellModel& cell, const DualTrajectory& header,
                    const CheckOptions& options);
  ~TrajectoryChecker();
  TrajectoryChecker(const TrajectoryChecker&) = delete;
  TrajectoryChecker& operator=(const TrajectoryChecker&) = delete;

  /// The next block of the path. `clearance_per_point`: empty, or one
  /// element a point of the block, which receives its smallest clearance
  /// (every part clearance exact, as CheckTrajectory's). Throws
  /// std::invalid_argument for a clearance span of another size, and what
  /// options.parallel's runner throws, after which the checker is not to be
  /// used again (part of the block may have been counted).
  void Check(std::span<const PairedPoint> block,
             std::span<double> clearance_per_point = {});
  /// The report of every point checked so far.
  FeasibilityReport Finish() const;
  /// What a checker holds for blocks of `block_points` points (bytes).
  static std::size_t BlockBytes(std::size_t block_points);

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace utcell::cell
