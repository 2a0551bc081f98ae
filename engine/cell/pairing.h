#pragma once

// Pairing of the master and slave probe poses along a scan path (seed 000
// §2.2, §3): both probes on the surface normal of each point, facing each
// other, the slave outside at its water path z2, the master inside beyond the
// wall at thickness + z1; then each robot's tool and flange poses in its own
// base (through the cell placement and the positioner angle) and the inverse
// kinematics along the path with configuration continuity.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <optional>
#include <span>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/core/parallel.h"
#include "engine/kinematics/opw.h"

namespace utcell::cell {

/// One scan point as the planner hands it over.
struct ScanPoint {
  /// The post-processed point frame {P_i} in W: origin on the scanned outer
  /// surface, Z = outward normal, X = the (constrained) scan direction.
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  /// Wall thickness along −Z (mm), > 0.
  double thickness_mm = 0;
  int line = 0;  ///< raster line number (for reports and the API)
  double u_mm = 0;
  double v_mm = 0;
};

struct PairingOptions {
  double slave_water_path_mm = 64;   ///< z2, outside, > 0
  double master_water_path_mm = 64;  ///< z1, inside, > 0
  /// Rotation (rad) of both tools about the probe axis relative to P (TM x =
  /// Rz(roll)·P x): constant along the path so that the tools keep the
  /// X-axis constraint. nullopt: chosen at the first point so that the
  /// extension arm's bar points along CellModel::exit_direction_W.
  std::optional<double> master_roll_rad;
  double slave_roll_rad = 0;
  /// Positioner angle for a non-tracking positioner; nullopt: the angle that
  /// turns the mean point normal to CellModel::patch_normal_C.
  std::optional<double> positioner_rad;
  /// Branch selection along the path (the config member is set internally).
  kinematics::SelectOptions select;
  /// Points sampled along the path to choose the starting branch.
  int branch_samples = 64;
  /// Where the two arms may be solved at once (the default: one after the
  /// other). The trajectory is the same whatever it is.
  Parallelism parallel;
};

/// One robot at one point. The poses are not stored (they are 3/4 of the
/// point's size and follow from the point frame, the trajectory's water paths
/// and rolls and the positioner angle): ToolInW and PosesAt compute them, bit
/// for bit as PairAndSolve did.
struct RobotPoint {
  kinematics::Joints q = kinematics::Joints::Zero();  ///< rad
  kinematics::Configuration config;
  /// A valid IK branch was selected; when false q holds the previous point's
  /// joints (or the clamped attempt at the first point).
  bool solved = false;
  bool reachable = false;  ///< some branch reaches the pose (maybe off limits)
  bool wrist_held = false;
  bool config_changed = false;  ///< had to leave the path's configuration
};

struct PairedPoint {
  ScanPoint point;
  double positioner_rad = 0;
  RobotPoint master;
  RobotPoint slave;
};

struct DualTrajectory {
  std::vector<PairedPoint> points;
  double master_roll_rad = 0;
  double slave_roll_rad = 0;
  /// z1 and z2 the probes were paired at (PairingOptions).
  double master_water_path_mm = 64;
  double slave_water_path_mm = 64;
  kinematics::Configuration master_config;  ///< the chosen starting branch
  kinematics::Configuration slave_config;
};

/// One robot's poses at one point.
struct RobotPoses {
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();  ///< tool in W
  Eigen::Isometry3d X_BT = Eigen::Isometry3d::Identity();  ///< tool in base
  Eigen::Isometry3d X_BF = Eigen::Isometry3d::Identity();  ///< flange in base
};

/// The tool of `robot` in W at point i of `trajectory` (ProbePoses of the
/// point frame with the trajectory's water paths and rolls). i < size.
Eigen::Isometry3d ToolInW(const DualTrajectory& trajectory, std::size_t i,
                          Robot robot);

/// The tool in W and the tool and flange in the robot's base at point i
/// (through the placement X_CW at the point's positioner angle): the IK
/// target X_BF is what the joints reach. i < size; never throws.
RobotPoses PosesAt(const CellModel& cell, const DualTrajectory& trajectory,
                   std::size_t i, Robot robot);

/// The two probe poses in W for one point: slave at X_WP·Trans(0, 0, z2)·
/// Rx(π)·Rz(slave_roll) (axis −Z, towards the part), master at X_WP·Trans(0,
/// 0, −(t + z1))·Rz(master_roll) (axis +Z, towards the wall from inside).
/// No checks.
void ProbePoses(const Eigen::Isometry3d& X_WP, double thickness_mm,
                double master_water_path_mm, double slave_water_path_mm,
                double master_roll_rad, double slave_roll_rad,
                Eigen::Isometry3d* X_WTM, Eigen::Isometry3d* X_WTS);

/// The roll about P's Z that points the master tool's bar (ToolModel::
/// bar_direction_T, or T x for a plain probe) closest to the exit direction.
double ChooseMasterRoll(const CellModel& cell, const Eigen::Isometry3d& X_WP);

/// The positioner angle (rad) that turns the normal n_W (in W) to
/// cell.patch_normal_C, taken as the 2π-multiple nearest `near_rad`. A normal
/// along the rotation axis gives near_rad.
double PositionerAngleFor(const CellModel& cell, const Eigen::Vector3d& n_W,
                          double near_rad);

/// Pairs and solves the whole path. Throws InvalidArgument("points", ...)
/// for an empty path or a non-positive or non-finite thickness
/// ("points[i].thickness_mm"), InvalidArgument("master_water_path_mm" /
/// "slave_water_path_mm", ...) for a non-positive water path. Unreachable
/// points are not errors: they are flagged (RobotPoint::solved) for the
/// checks to report. Also throws what options.parallel's runner throws.
DualTrajectory PairAndSolve(const CellModel& cell,
                            std::span<const ScanPoint> points,
                            const PairingOptions& options = {});

/// Same, in place: the caller has filled trajectory->points[i].point for
/// every point (the size of the path); everything else of the trajectory is
/// set here. Holds one representation of the path instead of two (the scan
/// points and the pairs). Throws as PairAndSolve.
void PairAndSolveInPlace(const CellModel& cell, DualTrajectory* trajectory,
                         const PairingOptions& options = {});

/// PairAndSolve a block of points at a time, for a path too long to hold
/// paired (a scan job's raster). What the pairing takes from the whole path
/// comes from a first pass over its points (Survey, every point in order):
/// the first point's frame (the master roll), the mean normal (a fixed
/// positioner's angle) or the range of the positioner's continuous angle
/// (the whole turns that centre it in the axis' travel), and the points the
/// starting branches are chosen on. Then Solve takes the path's blocks in
/// order, carrying each arm's previous joints and branch from block to
/// block. Blocks of any sizes give PairAndSolve's trajectory bit for bit
/// (PairAndSolveInPlace is this class over one block). Holds the sampled
/// points only (PairingOptions::branch_samples).
class PathPairing {
 public:
  /// A path of `points` points. Throws as PairAndSolve for an empty path or
  /// a bad water path.
  PathPairing(const CellModel& cell, std::size_t points,
              const PairingOptions& options);

  /// The next point of the first pass. Throws InvalidArgument
  /// ("points[i].thickness_mm") as PairAndSolve, std::logic_error past the
  /// path's end or after Solve.
  void Survey(const ScanPoint& point);

  /// The next block of the path: the caller has set block[k].point; the
  /// positioner angle and both arms are set here. The first call, after the
  /// last Survey, chooses the starting branches. Throws std::logic_error
  /// before the whole path is surveyed or past its end, and what
  /// options.parallel's runner throws, after which the pairing is not to be
  /// used again (an arm may have advanced into the block).
  void Solve(std::span<PairedPoint> block);

  /// The trajectory without points: water paths and rolls (the master's
  /// once the first point is surveyed), starting branches (after the first
  /// Solve).
  const DualTrajectory& header() const { return header_; }
  std::size_t points() const { return n_; }

 private:
  struct Arm {
    kinematics::Joints q_prev = kinematics::Joints::Zero();
    bool have_prev = false;
  };
  void Prepare();
  void SolveArm(Robot robot, std::span<PairedPoint> block, Arm* arm) const;

  const CellModel& cell_;
  std::size_t n_;
  PairingOptions options_;
  DualTrajectory header_;
  std::size_t surveyed_ = 0;
  std::size_t solved_ = 0;
  bool prepared_ = false;
  // The first pass: the mean normal (fixed positioner), the continuous angle
  // and its range (tracking positioner), the sampled points with their
  // angles before the shift by whole turns.
  Eigen::Vector3d normal_sum_ = Eigen::Vector3d::Zero();
  double angle_ = 0;
  double angle_lo_ = 0;
  double angle_hi_ = 0;
  std::size_t sample_count_ = 1;
  std::vector<PairedPoint> samples_;
  // Set by Prepare: the fixed angle or the tracking shift, and the second
  // pass's continuous angle.
  double fixed_angle_ = 0;
  double turns_ = 0;
  double solve_angle_ = 0;
  Arm master_, slave_;
};

/// The tool of `robot` in W at point `pp` of a trajectory with `header`'s
/// water paths and rolls: ToolInW without the trajectory's points. Never
/// throws.
Eigen::Isometry3d ToolInW(const DualTrajectory& header, const PairedPoint& pp,
                          Robot robot);
/// PosesAt of a point given apart from its trajectory. Never throws.
RobotPoses PosesOf(const CellModel& cell, const DualTrajectory& header,
                   const PairedPoint& pp, Robot robot);

/// Data of the joint-angle figure (seed 000 Fig. 9 and 11): per robot, per
/// joint, the joints (deg) at every point.
struct JointCurves {
  std::vector<double> index;
  std::array<std::vector<double>, 6> master_deg;
  std::array<std::vector<double>, 6> slave_deg;
};
JointCurves MakeJointCurves(const DualTrajectory& trajectory);

}  // namespace utcell::cell
