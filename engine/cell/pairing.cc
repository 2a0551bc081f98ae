#include "engine/cell/pairing.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "engine/cell/clearance.h"
#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::cell {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kRadPerDeg = kPi / 180;

double NearestMultiple(double angle, double near) {
  return angle + 2 * kPi * std::round((near - angle) / (2 * kPi));
}

// The joints' smallest distance to a limit (rad).
double LimitMargin(const kinematics::OpwModel& m, const kinematics::Joints& q) {
  return std::min((q - m.q_min_rad).minCoeff(), (m.q_max_rad - q).minCoeff());
}

// A margin score of one posture: the smallest of the margins, each divided
// by a scale at which it stops mattering; collisions dominate.
double PostureScore(const CellModel& cell, Robot robot,
                    const kinematics::OpwModel& m, const kinematics::Joints& q,
                    const Eigen::Isometry3d& X_CW) {
  const kinematics::SingularityMeasures s =
      kinematics::MeasureSingularity(m, q);
  double score =
      std::min({s.wrist_rad / (20 * kRadPerDeg),
                s.elbow_rad / (20 * kRadPerDeg), s.shoulder_radius_mm / 200.0,
                LimitMargin(m, q) / (10 * kRadPerDeg), 1.0});
  const double clearance = RobotPartClearance(cell, robot, X_CW, q);
  score = std::min(score, clearance / 50.0);
  return score;
}

struct RobotSetup {
  Robot robot;
  const kinematics::OpwModel* model;
  const ToolModel* tool;
  Eigen::Isometry3d X_BC;
  Eigen::Isometry3d X_TF;
};

RobotSetup SetupOf(const CellModel& cell, Robot robot) {
  if (robot == Robot::kMaster) {
    return {Robot::kMaster, &cell.master, &cell.master_tool,
            cell.X_CM.inverse(), cell.master_tool.X_FT.inverse()};
  }
  return {Robot::kSlave, &cell.slave, &cell.slave_tool, cell.X_CS.inverse(),
          cell.slave_tool.X_FT.inverse()};
}

// Rz(roll) as Eigen::AngleAxisd(roll, z) makes it, kept on this thread for
// the two rolls it was last asked (a trajectory has one roll per arm, the
// same at every point): the matrix is a function of the angle alone, so
// what is rotated by it below is, bit for bit, what the AngleAxis rotated.
const Eigen::Matrix3d& RollAboutZ(double roll_rad) {
  struct Entry {
    bool set = false;
    std::uint64_t bits = 0;
    Eigen::Matrix3d R;
  };
  thread_local Entry entries[2];
  thread_local int next = 0;
  const auto bits = std::bit_cast<std::uint64_t>(roll_rad);
  for (const Entry& e : entries)
    if (e.set && e.bits == bits) return e.R;
  Entry& e = entries[next];
  next = 1 - next;
  e = {
      true, bits,
      Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix()};
  return e.R;
}

Eigen::Isometry3d SlaveToolInW(const Eigen::Isometry3d& X_WP,
                               double slave_water_path_mm,
                               double slave_roll_rad) {
  // X_WP·Trans·Rx(π)·Rz(roll), left to right as Eigen's Transform ·
  // AngleAxis does it (rotate: linear *= the axis's rotation matrix).
  static const Eigen::Matrix3d kFlip =
      Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Eigen::Isometry3d X = X_WP * Eigen::Translation3d(0, 0, slave_water_path_mm);
  X.rotate(kFlip);
  X.rotate(RollAboutZ(slave_roll_rad));
  return X;
}

Eigen::Isometry3d MasterToolInW(const Eigen::Isometry3d& X_WP,
                                double thickness_mm,
                                double master_water_path_mm,
                                double master_roll_rad) {
  Eigen::Isometry3d X =
      X_WP * Eigen::Translation3d(0, 0, -(thickness_mm + master_water_path_mm));
  X.rotate(RollAboutZ(master_roll_rad));
  return X;
}

Eigen::Isometry3d PointToolInW(const DualTrajectory& t, const PairedPoint& pp,
                               Robot robot) {
  return robot == Robot::kMaster
             ? MasterToolInW(pp.point.X_WP, pp.point.thickness_mm,
                             t.master_water_path_mm, t.master_roll_rad)
             : SlaveToolInW(pp.point.X_WP, t.slave_water_path_mm,
                            t.slave_roll_rad);
}

// The tool and flange in the base, from the tool in W and the placement.
RobotPoses Poses(const CellModel& cell, const RobotSetup& r,
                 const DualTrajectory& t, const PairedPoint& pp) {
  RobotPoses p;
  p.X_WT = PointToolInW(t, pp, r.robot);
  const Eigen::Isometry3d X_CW = PartPlacement(cell, pp.positioner_rad);
  p.X_BT = r.X_BC * X_CW * p.X_WT;
  p.X_BF = p.X_BT * r.X_TF;
  return p;
}

// Picks the starting configuration: the branch whose worst posture score over
// the points sampled along the path is largest (unsolvable samples count −1).
kinematics::Configuration ChooseStartConfig(
    const CellModel& cell, const RobotSetup& r, const DualTrajectory& header,
    std::span<const PairedPoint> samples) {
  std::array<double, 8> worst;
  worst.fill(std::numeric_limits<double>::infinity());
  kinematics::IkSolutions sol;
  for (const PairedPoint& pp : samples) {
    const Eigen::Isometry3d X_CW = PartPlacement(cell, pp.positioner_rad);
    kinematics::InverseKinematics(*r.model, Poses(cell, r, header, pp).X_BF,
                                  &sol);
    for (int b = 0; b < 8; ++b) {
      const double score =
          sol.branch[b].valid()
              ? PostureScore(cell, r.robot, *r.model, sol.branch[b].q, X_CW)
              : -1.0;
      worst[b] = std::min(worst[b], score);
    }
  }
  int best = 0;
  for (int b = 1; b < 8; ++b) {
    if (worst[b] > worst[best]) best = b;
  }
  return sol.branch[best].config;
}

// The path's k-th of `count` sampled points, for the starting branch.
std::size_t SampleIndex(std::size_t n, std::size_t count, std::size_t k) {
  return count == 1 ? 0 : (n - 1) * k / (count - 1);
}

}  // namespace

void ProbePoses(const Eigen::Isometry3d& X_WP, double thickness_mm,
                double master_water_path_mm, double slave_water_path_mm,
                double master_roll_rad, double slave_roll_rad,
                Eigen::Isometry3d* X_WTM, Eigen::Isometry3d* X_WTS) {
  *X_WTS = SlaveToolInW(X_WP, slave_water_path_mm, slave_roll_rad);
  *X_WTM =
      MasterToolInW(X_WP, thickness_mm, master_water_path_mm, master_roll_rad);
}

Eigen::Isometry3d ToolInW(const DualTrajectory& trajectory, std::size_t i,
                          Robot robot) {
  assert(i < trajectory.points.size());
  return PointToolInW(trajectory, trajectory.points[i], robot);
}

RobotPoses PosesAt(const CellModel& cell, const DualTrajectory& trajectory,
                   std::size_t i, Robot robot) {
  assert(i < trajectory.points.size());
  return Poses(cell, SetupOf(cell, robot), trajectory, trajectory.points[i]);
}

double ChooseMasterRoll(const CellModel& cell, const Eigen::Isometry3d& X_WP) {
  Eigen::Vector3d bar_T = cell.master_tool.bar_direction_T;
  if (bar_T.squaredNorm() == 0) bar_T = Eigen::Vector3d::UnitX();
  const Eigen::Vector3d e_P = X_WP.linear().transpose() * cell.exit_direction_W;
  if (std::hypot(e_P.x(), e_P.y()) < 1e-9) return 0.0;
  // Rz(roll) turns the bar's in-plane angle onto the exit's.
  return std::atan2(e_P.y(), e_P.x()) - std::atan2(bar_T.y(), bar_T.x());
}

double PositionerAngleFor(const CellModel& cell, const Eigen::Vector3d& n_W,
                          double near_rad) {
  const Eigen::Vector3d a = cell.positioner.X_AW.linear() * n_W;
  const Eigen::Vector3d t =
      cell.positioner.X_CA.linear().transpose() * cell.patch_normal_C;
  if (std::hypot(a.x(), a.y()) < 1e-9 || std::hypot(t.x(), t.y()) < 1e-9) {
    return near_rad;
  }
  const double angle = std::atan2(t.y(), t.x()) - std::atan2(a.y(), a.x());
  return NearestMultiple(angle, near_rad);
}

DualTrajectory PairAndSolve(const CellModel& cell,
                            std::span<const ScanPoint> points,
                            const PairingOptions& options) {
  DualTrajectory traj;
  traj.points.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i)
    traj.points[i].point = points[i];
  PairAndSolveInPlace(cell, &traj, options);
  return traj;
}

void PairAndSolveInPlace(const CellModel& cell, DualTrajectory* trajectory,
                         const PairingOptions& options) {
  std::vector<PairedPoint>& points = trajectory->points;
  PathPairing pairing(cell, points.size(), options);
  for (const PairedPoint& pp : points) pairing.Survey(pp.point);
  pairing.Solve(points);
  std::vector<PairedPoint> solved;
  solved.swap(points);
  *trajectory = pairing.header();
  trajectory->points.swap(solved);
}

PathPairing::PathPairing(const CellModel& cell, std::size_t points,
                         const PairingOptions& options)
    : cell_(cell), n_(points), options_(options) {
  if (n_ == 0) {
    throw InvalidArgument("points",
                          "the path has no points; plan a raster "
                          "with at least one point");
  }
  if (!(options.master_water_path_mm > 0) ||
      !std::isfinite(options.master_water_path_mm)) {
    throw InvalidArgument("master_water_path_mm",
                          "master water path " +
                              FormatNumber(options.master_water_path_mm) +
                              " mm must be finite and > 0");
  }
  if (!(options.slave_water_path_mm > 0) ||
      !std::isfinite(options.slave_water_path_mm)) {
    throw InvalidArgument("slave_water_path_mm",
                          "slave water path " +
                              FormatNumber(options.slave_water_path_mm) +
                              " mm must be finite and > 0");
  }
  header_.slave_roll_rad = options.slave_roll_rad;
  header_.master_water_path_mm = options.master_water_path_mm;
  header_.slave_water_path_mm = options.slave_water_path_mm;
  if (options.master_roll_rad.has_value())
    header_.master_roll_rad = *options.master_roll_rad;
  angle_ = options.positioner_rad.value_or(0.0);
  angle_lo_ = std::numeric_limits<double>::infinity();
  angle_hi_ = -angle_lo_;
  sample_count_ = std::min<std::size_t>(
      n_, static_cast<std::size_t>(std::max(1, options.branch_samples)));
  samples_.reserve(sample_count_);
}

void PathPairing::Survey(const ScanPoint& point) {
  if (surveyed_ == n_ || prepared_)
    throw std::logic_error("PathPairing::Survey: past the path's " +
                           std::to_string(n_) + " points or after Solve");
  const std::size_t i = surveyed_;
  const double thickness_mm = point.thickness_mm;
  if (!(thickness_mm > 0) || !std::isfinite(thickness_mm)) {
    throw InvalidArgument("points[" + std::to_string(i) + "].thickness_mm",
                          "wall thickness " + FormatNumber(thickness_mm) +
                              " mm at point " + std::to_string(i) +
                              " must be finite and > 0");
  }
  if (i == 0 && !options_.master_roll_rad.has_value())
    header_.master_roll_rad = ChooseMasterRoll(cell_, point.X_WP);
  const Eigen::Vector3d normal = point.X_WP.linear().col(2);
  if (cell_.positioner.track_each_point) {
    // Continuous along the path; Prepare shifts the whole path by whole
    // turns.
    angle_ = PositionerAngleFor(cell_, normal, angle_);
    angle_lo_ = std::min(angle_lo_, angle_);
    angle_hi_ = std::max(angle_hi_, angle_);
  } else if (!options_.positioner_rad.has_value()) {
    normal_sum_ += normal;
  }
  if (samples_.size() < sample_count_ &&
      i == SampleIndex(n_, sample_count_, samples_.size())) {
    PairedPoint sample;
    sample.point = point;
    sample.positioner_rad = angle_;
    samples_.push_back(sample);
  }
  ++surveyed_;
}

void PathPairing::Prepare() {
  if (surveyed_ != n_)
    throw std::logic_error("PathPairing::Solve: " + std::to_string(surveyed_) +
                           " of the path's " + std::to_string(n_) +
                           " points surveyed");
  if (cell_.positioner.track_each_point) {
    // Centred in the middle of the axis' travel, so that a scan all round a
    // tube (2π of travel) fits the axis' limits.
    const double middle =
        0.5 * (cell_.positioner.min_rad + cell_.positioner.max_rad);
    turns_ = std::round((middle - 0.5 * (angle_lo_ + angle_hi_)) /
                        (2 * std::numbers::pi));
    for (PairedPoint& s : samples_)
      s.positioner_rad += turns_ * 2 * std::numbers::pi;
    solve_angle_ = options_.positioner_rad.value_or(0.0);
  } else {
    fixed_angle_ = options_.positioner_rad.has_value()
                       ? *options_.positioner_rad
                       : PositionerAngleFor(cell_, normal_sum_, 0.0);
    for (PairedPoint& s : samples_) s.positioner_rad = fixed_angle_;
  }
  header_.master_config = ChooseStartConfig(
      cell_, SetupOf(cell_, Robot::kMaster), header_, samples_);
  header_.slave_config = ChooseStartConfig(cell_, SetupOf(cell_, Robot::kSlave),
                                           header_, samples_);
  samples_ = {};
  prepared_ = true;
}

void PathPairing::Solve(std::span<PairedPoint> block) {
  if (!prepared_) Prepare();
  if (block.size() > n_ - solved_)
    throw std::logic_error(
        "PathPairing::Solve: " + std::to_string(solved_ + block.size()) +
        " points, past the path's " + std::to_string(n_));
  for (PairedPoint& pp : block) {
    if (cell_.positioner.track_each_point) {
      solve_angle_ = PositionerAngleFor(cell_, pp.point.X_WP.linear().col(2),
                                        solve_angle_);
      pp.positioner_rad = solve_angle_;
      pp.positioner_rad += turns_ * 2 * std::numbers::pi;
    } else {
      pp.positioner_rad = fixed_angle_;
    }
    // A trajectory solved before is solved afresh.
    pp.master = pp.slave = RobotPoint{};
  }
  // The arms are solved independently (each writes only its own RobotPoint
  // and state): at once when the caller lends a runner.
  options_.parallel.Run(2, [&](std::size_t k) {
    if (k == 0) {
      SolveArm(Robot::kMaster, block, &master_);
    } else {
      SolveArm(Robot::kSlave, block, &slave_);
    }
  });
  solved_ += block.size();
}

void PathPairing::SolveArm(Robot robot, std::span<PairedPoint> block,
                           Arm* arm) const {
  const bool master = robot == Robot::kMaster;
  const RobotSetup r = SetupOf(cell_, robot);
  const kinematics::Configuration config =
      master ? header_.master_config : header_.slave_config;
  kinematics::SelectOptions with_config = options_.select;
  with_config.config = config;
  kinematics::SelectOptions any = options_.select;
  any.config.reset();
  kinematics::IkSolutions sol;
  kinematics::Selection sel;
  kinematics::Joints& q_prev = arm->q_prev;
  bool& have_prev = arm->have_prev;
  for (PairedPoint& pp : block) {
    RobotPoint& rp = master ? pp.master : pp.slave;
    kinematics::InverseKinematics(*r.model, Poses(cell_, r, header_, pp).X_BF,
                                  &sol, q_prev);
    rp.reachable = false;
    for (const auto& b : sol.branch) rp.reachable = rp.reachable || b.reachable;
    bool ok = false;
    if (!have_prev) {
      // First point: the chosen configuration, else the best-scoring one.
      const auto& b = sol.branch[kinematics::BranchIndex(config)];
      if (b.valid()) {
        ok = kinematics::SelectNearest(*r.model, sol, b.q, with_config, &sel);
      }
      if (!ok) {
        int best = -1;
        double best_score = -std::numeric_limits<double>::infinity();
        const Eigen::Isometry3d X_CW = PartPlacement(cell_, pp.positioner_rad);
        for (int i = 0; i < 8; ++i) {
          if (!sol.branch[i].valid()) continue;
          const double s =
              PostureScore(cell_, r.robot, *r.model, sol.branch[i].q, X_CW);
          if (s > best_score) {
            best_score = s;
            best = i;
          }
        }
        if (best >= 0) {
          ok = kinematics::SelectNearest(*r.model, sol, sol.branch[best].q, any,
                                         &sel);
          rp.config_changed = ok;
        }
      }
    } else {
      ok = kinematics::SelectNearest(*r.model, sol, q_prev, with_config, &sel);
      if (!ok) {
        ok = kinematics::SelectNearest(*r.model, sol, q_prev, any, &sel);
        rp.config_changed = ok;
      }
    }
    rp.solved = ok;
    if (ok) {
      rp.q = sel.q;
      rp.config = sel.config;
      rp.wrist_held = sel.wrist_held;
      q_prev = sel.q;
      have_prev = true;
    } else {
      // Hold the previous joints so the curves stay readable; the checks
      // report the point.
      rp.q = have_prev ? q_prev : sol.branch[0].q;
      rp.config = kinematics::ConfigurationOf(*r.model, rp.q);
    }
  }
}

Eigen::Isometry3d ToolInW(const DualTrajectory& header, const PairedPoint& pp,
                          Robot robot) {
  return PointToolInW(header, pp, robot);
}

RobotPoses PosesOf(const CellModel& cell, const DualTrajectory& header,
                   const PairedPoint& pp, Robot robot) {
  return Poses(cell, SetupOf(cell, robot), header, pp);
}

JointCurves MakeJointCurves(const DualTrajectory& trajectory) {
  JointCurves c;
  const std::size_t n = trajectory.points.size();
  c.index.resize(n);
  for (int j = 0; j < 6; ++j) {
    c.master_deg[j].resize(n);
    c.slave_deg[j].resize(n);
  }
  for (std::size_t i = 0; i < n; ++i) {
    c.index[i] = static_cast<double>(i);
    for (int j = 0; j < 6; ++j) {
      c.master_deg[j][i] = trajectory.points[i].master.q[j] / kRadPerDeg;
      c.slave_deg[j][i] = trajectory.points[i].slave.q[j] / kRadPerDeg;
    }
  }
  return c;
}

}  // namespace utcell::cell
