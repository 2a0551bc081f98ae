#include "engine/cell/checks.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdio>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::cell {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBig = 1e300;
// Points whose collisions are computed together (in parallel) before they
// are noted in order: 4096 × 0.5 kB.
constexpr std::size_t kCollisionBlock = 4096;

enum CheckId {
  kReach,
  kJointLimits,
  kJointSpeed,
  kWrist,
  kElbow,
  kShoulder,
  kJump,
  kPositionerSpeed,
  kCollisionPart,
  kCollisionRobots,
  kCollisionSelf,
  kCollisionFloor,
  kNumChecks
};
constexpr const char* kCheckNames[kNumChecks] = {"reach",
                                                 "joint_limits",
                                                 "joint_speed",
                                                 "singularity_wrist",
                                                 "singularity_elbow",
                                                 "singularity_shoulder",
                                                 "orientation_jump",
                                                 "positioner_speed",
                                                 "collision_part",
                                                 "collision_robots",
                                                 "collision_self",
                                                 "collision_floor"};
constexpr const char* kCheckUnits[kNumChecks] = {"mm",  "rad", "ratio", "rad",
                                                 "rad", "mm",  "rad",   "ratio",
                                                 "mm",  "mm",  "mm",    "mm"};
// true: the worst value is the largest (exceeding a maximum).
constexpr bool kWorstIsMax[kNumChecks] = {true,  false, true,  false,
                                          false, false, true,  true,
                                          false, false, false, false};
constexpr const char* kRobotNames[4] = {"master", "slave", "both",
                                        "positioner"};
constexpr const char* kLinkNames[kArmCapsules] = {
    "base", "shoulder", "upper_arm", "forearm", "wrist"};

struct Accumulator {
  std::size_t first = 0;
  std::size_t count = 0;
  double worst = 0;
  double limit = 0;
  int detail = -1;  // a joint index for joint checks
};

struct Accumulators {
  Accumulator a[kNumChecks][4];
  void Add(CheckId check, int robot, std::size_t index, double value,
           double limit, int detail = -1) {
    Accumulator& acc = a[check][robot];
    const bool worse =
        acc.count == 0 ||
        (kWorstIsMax[check] ? value > acc.worst : value < acc.worst);
    if (acc.count == 0) acc.first = index;
    ++acc.count;
    acc.limit = limit;
    if (worse) {
      acc.worst = value;
      acc.detail = detail;
    }
  }
};

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g", v);
  return buf;
}

std::string DescribeValue(CheckId check, double v) {
  if (std::string(kCheckUnits[check]) == "rad") {
    return Fmt(v * 180 / kPi) + "°";
  }
  if (std::string(kCheckUnits[check]) == "mm") return Fmt(v) + " mm";
  return Fmt(v);
}

std::string Message(CheckId check, int robot, const Accumulator& acc) {
  const std::string who = kRobotNames[robot];
  const std::string where = " at " + std::to_string(acc.count) +
                            " point(s), first at point " +
                            std::to_string(acc.first);
  const std::string joint =
      acc.detail >= 0 ? " (J" + std::to_string(acc.detail + 1) + ")" : "";
  const std::string worst = DescribeValue(check, acc.worst);
  const std::string limit = DescribeValue(check, acc.limit);
  switch (check) {
    case kReach:
      return who + " cannot reach the tool pose" + where + ": up to " + worst +
             " beyond its reach; move the part or the robot";
    case kJointLimits:
      if (acc.worst < 0) {
        return who + " joint" + joint + " exceeds its limit by " +
               DescribeValue(check, -acc.worst) + where +
               "; no IK branch stays within the limits";
      }
      return who + " joint" + joint + " comes within " + worst +
             " of its limit (margin " + limit + ")" + where;
    case kJointSpeed:
      return who + " joint" + joint + " needs " + worst +
             "× its maximum speed" + where + "; lower speed_mm_per_s";
    case kWrist:
      return who + " passes near the wrist singularity: |q5| = " + worst +
             " < " + limit + where;
    case kElbow:
      return who + " passes near the elbow singularity: |q3| = " + worst +
             " < " + limit + where;
    case kShoulder:
      return who + " wrist centre comes within " + worst +
             " of the J1 axis (margin " + limit + ")" + where;
    case kJump:
      return who + " joint" + joint + " jumps by " + worst +
             " between neighbouring points (limit " + limit + ")" + where +
             "; the tool turns about its axis (is the X-axis constraint on?)";
    case kPositionerSpeed:
      return "positioner needs " + worst + "× its maximum speed" + where;
    case kCollisionPart:
      return who + " collides with the part: clearance " + worst + " < " +
             limit + where;
    case kCollisionRobots:
      return "master and slave collide: clearance " + worst + " < " + limit +
             where;
    case kCollisionSelf:
      return who + " tool hits its own arm: clearance " + worst + " < " +
             limit + where;
    case kCollisionFloor:
      return who + " goes below the floor: clearance " + worst + " < " + limit +
             where;
    case kNumChecks:
      break;
  }
  return "";
}

double LimitMarginJoint(const kinematics::OpwModel& m,
                        const kinematics::Joints& q, int* joint) {
  double best = kBig;
  for (int j = 0; j < 6; ++j) {
    const double d = std::min(q[j] - m.q_min_rad[j], m.q_max_rad[j] - q[j]);
    if (d < best) {
      best = d;
      *joint = j;
    }
  }
  return best;
}

// How far (mm) the wrist centre of a flange pose lies outside the shell the
// arm can reach (≤ 0: inside).
double BeyondReach(const kinematics::OpwModel& m,
                   const Eigen::Isometry3d& X_BF) {
  const Eigen::Vector3d c = X_BF.translation() - m.c4_mm * X_BF.linear().col(2);
  const double r = std::hypot(c.x(), c.y());
  const double k = std::hypot(m.a2_mm, m.c3_mm);
  const double d = std::hypot(r - m.a1_mm, c.z() - m.c1_mm);
  return std::max(d - (m.c2_mm + k), std::abs(m.c2_mm - k) - d);
}

// What the collision checks find at one point: a pure function of the point,
// so that blocks of points are computed in parallel and then taken in
// order (CheckTrajectory's report does not depend on the thread count).
struct PointCollisions {
  struct SelfHit {
    double d;
    int tool, link;
  };
  struct RobotResult {
    double part_min = kBig;  // kBig: every capsule skipped
    int worst_capsule = -1;
    double floor_min = kBig;
    int self_hits = 0;
    std::array<SelfHit, kMaxToolCapsules * 3> self;
  };
  RobotResult robot[2];
  double robots_min = kBig;
  int ra = -1, rb = -1;  // capsules of the closest robot pair; −1: skipped
  double point_min = kBig;
};

// Part clearances carried from point to point along a run of neighbouring
// points. A capsule's clearance to the part is 1-Lipschitz in its ends:
// moving them by at most δ moves every point of the segment by at most δ,
// and the (signed) distance to a fixed solid changes by at most that. So a
// lower bound d on it at an earlier point, less how far its ends have moved
// since in W, is a lower bound here. Where that reaches what could still
// matter, the capsule's exact clearance is not computed: at or above both
// the collision limit (no violation) and the least exact part clearance of
// the robot over the run so far (the report's minima are at or below it, and
// a tie keeps the earlier point). The point then reports the bound, which
// changes none of CheckTrajectory's results: they are the same as with the
// exact clearance at every point (tests/engine/cell/checks_test.cc).
struct PartBounds {
  struct Track {
    bool valid = false;
    double d = 0;  // lower bound on the clearance where the ends were a, b
    Eigen::Vector3d a, b;
  };
  std::array<Track, kMaxRobotCapsules> track[2];
  double least_exact[2] = {kBig, kBig};
};

PointCollisions CollisionsAt(const CellModel& cell, const PairedPoint& pp,
                             const PartGeometry& part, const CheckOptions& opt,
                             PartBounds* bounds) {
  PointCollisions out;
  std::array<Capsule, kMaxRobotCapsules> caps[2];
  int ncaps[2];
  ncaps[0] = RobotCapsules(cell, Robot::kMaster, pp.master.q, &caps[0]);
  ncaps[1] = RobotCapsules(cell, Robot::kSlave, pp.slave.q, &caps[1]);
  // The capsules' bounding spheres, for the capsule-capsule bounds below.
  std::array<CapsuleSphere, kMaxRobotCapsules> spheres[2];
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < ncaps[r]; ++c) spheres[r][c] = SphereOf(caps[r][c]);
  }
  const Eigen::Isometry3d X_WC =
      PartPlacement(cell, pp.positioner_rad).inverse();
  double& point_min = out.point_min;
  for (int r = 0; r < 2; ++r) {
    PointCollisions::RobotResult& res = out.robot[r];
    const double matters = bounds == nullptr ? kBig
                                             : std::max(bounds->least_exact[r],
                                                        opt.min_clearance_mm);
    for (int c = ncaps[r] - 1; c >= 0; --c) {
      // Exact where it can lower the minimum, a skipped bound elsewhere;
      // tool first, as in RobotPartClearance.
      const Capsule capsule = Transformed(X_WC, caps[r][c]);
      double d;
      if (bounds == nullptr) {
        d = CapsulePart(capsule, part, res.part_min);
      } else {
        PartBounds::Track& t = bounds->track[r][c];
        const double carried =
            t.valid ? t.d - std::sqrt(std::max((capsule.a - t.a).squaredNorm(),
                                               (capsule.b - t.b).squaredNorm()))
                    : -kBig;
        if (carried >= matters) {
          d = carried;
        } else {
          // A part whose bound reaches what still matters is not computed
          // exactly either: a value at or above `matters` changes nothing
          // (as a carried bound), and one at or above the point's least so
          // far does not lower it.
          d = CapsulePartBounded(capsule, part,
                                 std::min(res.part_min, matters));
          t = {true, d, capsule.a, capsule.b};
        }
      }
      if (d < res.part_min) {
        res.part_min = d;
        res.worst_capsule = c;
      }
    }
    // A carried bound never lowers it (it is ≥ least_exact), so this is the
    // least exact clearance.
    if (bounds != nullptr)
      bounds->least_exact[r] = std::min(bounds->least_exact[r], res.part_min);
    if (res.part_min < kBig) point_min = std::min(point_min, res.part_min);
    // The floor, for everything but the base column.
    for (int c = 1; c < ncaps[r]; ++c) {
      res.floor_min =
          std::min(res.floor_min, std::min(caps[r][c].a.z(), caps[r][c].b.z()) -
                                      caps[r][c].radius_mm);
    }
    // The tool against the robot's own base, shoulder and upper arm.
    for (int t = kArmCapsules; t < ncaps[r]; ++t) {
      for (int l = 0; l < 3; ++l) {
        if (CapsuleCapsuleLowerBound(spheres[r][t], spheres[r][l]) >=
            opt.min_clearance_mm) {
          continue;
        }
        const double d = CapsuleCapsuleClearance(caps[r][t], caps[r][l]);
        if (d < opt.min_clearance_mm) {
          res.self[res.self_hits++] = {d, t, l};
          point_min = std::min(point_min, d);
        }
      }
    }
  }
  for (int a = 0; a < ncaps[0]; ++a) {
    for (int b = 0; b < ncaps[1]; ++b) {
      if (CapsuleCapsuleLowerBound(spheres[0][a], spheres[1][b]) >=
          std::min(out.robots_min, point_min)) {
        continue;
      }
      const double d = CapsuleCapsuleClearance(caps[0][a], caps[1][b]);
      if (d < out.robots_min) {
        out.robots_min = d;
        out.ra = a;
        out.rb = b;
      }
    }
  }
  if (out.ra >= 0) point_min = std::min(point_min, out.robots_min);
  return out;
}

// The collisions of `points` (out.size() of them), in opt.parallel's
// width of shares; each share carries part clearance bounds from point to
// point (PartBounds) unless `exact` asks for every point's clearance.
void CollisionsOfBlock(const CellModel& cell,
                       std::span<const PairedPoint> points,
                       const PartGeometry& part, const CheckOptions& opt,
                       bool exact, std::span<PointCollisions> out) {
  const std::size_t n = out.size();
  const std::size_t shares = std::clamp<std::size_t>(
      opt.parallel.width, 1, std::max<std::size_t>(n, 1));
  opt.parallel.Run(shares, [&](std::size_t k) {
    PartBounds bounds;
    PartBounds* carried = exact ? nullptr : &bounds;
    for (std::size_t j = k * n / shares; j < (k + 1) * n / shares; ++j)
      out[j] = CollisionsAt(cell, points[j], part, opt, carried);
  });
}

}  // namespace

const Violation* FeasibilityReport::Find(const std::string& check,
                                         const std::string& robot) const {
  for (const Violation& v : violations) {
    if (v.check == check && (robot.empty() || v.robot == robot)) return &v;
  }
  return nullptr;
}

namespace {
void CheckOptionsOrThrow(const CheckOptions& opt) {
  if (!(opt.speed_mm_per_s > 0) || !std::isfinite(opt.speed_mm_per_s)) {
    throw InvalidArgument("speed_mm_per_s",
                          "scan speed " + FormatNumber(opt.speed_mm_per_s) +
                              " mm/s must be finite and > 0");
  }
  if (opt.joint_limit_margin_rad < 0 || opt.wrist_margin_rad < 0 ||
      opt.elbow_margin_rad < 0 || opt.shoulder_margin_mm < 0 ||
      opt.max_joint_step_rad <= 0 || opt.max_speed_ratio <= 0) {
    throw InvalidArgument("check_options",
                          "margins must be ≥ 0 and the step and speed "
                          "bounds > 0");
  }
  if (opt.parallel.width < 1) {
    throw InvalidArgument("parallel.width", "parallel.width must be >= 1");
  }
}

}  // namespace

struct TrajectoryChecker::State {
  State(const CellModel& c, const DualTrajectory& h, const CheckOptions& o)
      : cell(c), header(h), opt(o) {}
  const CellModel& cell;
  const DualTrajectory& header;  // its water paths and rolls
  CheckOptions opt;
  FeasibilityReport rep;
  Accumulators acc;
  std::vector<PointCollisions> collisions;  // of one block
  PairedPoint prev;                      // the last point of the block before
  int min_pair_a = -1, min_pair_b = -1;  // capsule ids; b = −1: the part
  int min_pair_robot = 0;
  int min_pair_kind = 0;  // 0 part, 1 robots, 2 self, 3 floor
};

TrajectoryChecker::TrajectoryChecker(const CellModel& cell,
                                     const DualTrajectory& header,
                                     const CheckOptions& options) {
  CheckOptionsOrThrow(options);
  state_ = std::make_unique<State>(cell, header, options);
}

TrajectoryChecker::~TrajectoryChecker() = default;

std::size_t TrajectoryChecker::BlockBytes(std::size_t block_points) {
  return sizeof(State) +
         std::min(block_points, kCollisionBlock) * sizeof(PointCollisions);
}

void TrajectoryChecker::Check(std::span<const PairedPoint> block,
                              std::span<double> clearance_per_point) {
  if (!clearance_per_point.empty() &&
      clearance_per_point.size() != block.size())
    throw std::invalid_argument("TrajectoryChecker::Check: " +
                                std::to_string(clearance_per_point.size()) +
                                " clearances for " +
                                std::to_string(block.size()) + " points");
  State& state = *state_;
  const CellModel& cell = state.cell;
  const DualTrajectory& header = state.header;
  const CheckOptions& opt = state.opt;
  FeasibilityReport& rep = state.rep;
  Accumulators& acc = state.acc;
  const PartGeometry& part = cell.part_geometry;
  const std::size_t first = rep.points;
  const std::size_t count = block.size();
  std::vector<PointCollisions>& collisions = state.collisions;
  collisions.clear();
  std::size_t block_first = 0;
  int& min_pair_a = state.min_pair_a;
  int& min_pair_b = state.min_pair_b;
  int& min_pair_robot = state.min_pair_robot;
  int& min_pair_kind = state.min_pair_kind;

  for (std::size_t k = 0; k < count; ++k) {
    const std::size_t i = first + k;
    const PairedPoint& pp = block[k];
    const PairedPoint* prev =
        k > 0 ? &block[k - 1] : (first > 0 ? &state.prev : nullptr);
    double dt = 0;
    if (prev != nullptr) {
      dt = (pp.point.X_WP.translation() - prev->point.X_WP.translation())
               .norm() /
           opt.speed_mm_per_s;
      if (dt > 0) {
        const double ratio =
            std::abs(pp.positioner_rad - prev->positioner_rad) / dt /
            cell.positioner.max_speed_rad_per_s;
        rep.max_positioner_speed_ratio =
            std::max(rep.max_positioner_speed_ratio, ratio);
        if (ratio > opt.max_speed_ratio) {
          acc.Add(kPositionerSpeed, 3, i, ratio, opt.max_speed_ratio);
        }
      }
    }
    for (int r = 0; r < 2; ++r) {
      const bool master = r == 0;
      const RobotPoint& rp = master ? pp.master : pp.slave;
      const kinematics::OpwModel& m = master ? cell.master : cell.slave;
      RobotStats& st = master ? rep.master : rep.slave;
      if (!rp.solved) {
        ++st.unsolved;
        if (!rp.reachable) {
          const Robot robot = master ? Robot::kMaster : Robot::kSlave;
          acc.Add(kReach, r, i,
                  BeyondReach(m, PosesOf(cell, header, pp, robot).X_BF), 0.0);
        } else {
          int j = -1;
          const double margin = LimitMarginJoint(m, rp.q, &j);
          acc.Add(kJointLimits, r, i, margin, opt.joint_limit_margin_rad, j);
        }
      } else {
        int j = -1;
        const double margin = LimitMarginJoint(m, rp.q, &j);
        st.min_limit_margin_rad = std::min(st.min_limit_margin_rad, margin);
        if (margin < opt.joint_limit_margin_rad) {
          acc.Add(kJointLimits, r, i, margin, opt.joint_limit_margin_rad, j);
        }
        const kinematics::SingularityMeasures s =
            kinematics::MeasureSingularity(m, rp.q);
        st.min_wrist_rad = std::min(st.min_wrist_rad, s.wrist_rad);
        st.min_elbow_rad = std::min(st.min_elbow_rad, s.elbow_rad);
        st.min_shoulder_mm = std::min(st.min_shoulder_mm, s.shoulder_radius_mm);
        if (s.wrist_rad < opt.wrist_margin_rad) {
          acc.Add(kWrist, r, i, s.wrist_rad, opt.wrist_margin_rad);
        }
        if (s.elbow_rad < opt.elbow_margin_rad) {
          acc.Add(kElbow, r, i, s.elbow_rad, opt.elbow_margin_rad);
        }
        if (s.shoulder_radius_mm < opt.shoulder_margin_mm) {
          acc.Add(kShoulder, r, i, s.shoulder_radius_mm,
                  opt.shoulder_margin_mm);
        }
      }
      if (prev != nullptr && rp.solved &&
          (master ? prev->master.solved : prev->slave.solved)) {
        const kinematics::Joints dq =
            (rp.q - (master ? prev->master.q : prev->slave.q)).cwiseAbs();
        int jmax = 0;
        const double step = dq.maxCoeff(&jmax);
        if (step > st.max_joint_step_rad) {
          st.max_joint_step_rad = step;
          st.max_step_joint = jmax;
          st.max_step_index = i;
        }
        if (step > opt.max_joint_step_rad) {
          acc.Add(kJump, r, i, step, opt.max_joint_step_rad, jmax);
        }
        if (dt > 0) {
          int js = 0;
          const double ratio =
              (dq.array() / m.max_speed_rad_per_s.array()).maxCoeff(&js) / dt;
          st.max_speed_ratio = std::max(st.max_speed_ratio, ratio);
          if (ratio > opt.max_speed_ratio) {
            acc.Add(kJointSpeed, r, i, ratio, opt.max_speed_ratio, js);
          }
        }
      }
    }
    if (!opt.check_collisions) continue;

    // Collisions, with the joints as solved (held joints at unsolved points):
    // computed a block ahead (in parallel when the caller lends a runner),
    // noted here in point order.
    if (k == block_first + collisions.size()) {
      block_first = k;
      collisions.resize(std::min(kCollisionBlock, count - k));
      CollisionsOfBlock(cell, block.subspan(k, collisions.size()), part, opt,
                        /*exact=*/!clearance_per_point.empty(), collisions);
    }
    const PointCollisions& pc = collisions[k - block_first];
    auto note = [&](double d, int kind, int robot, int a, int b) {
      if (d < rep.min_clearance_mm) {
        rep.min_clearance_mm = d;
        rep.min_clearance_index = i;
        min_pair_kind = kind;
        min_pair_robot = robot;
        min_pair_a = a;
        min_pair_b = b;
      }
    };
    for (int r = 0; r < 2; ++r) {
      RobotStats& st = r == 0 ? rep.master : rep.slave;
      const PointCollisions::RobotResult& res = pc.robot[r];
      if (res.part_min < kBig) {
        st.min_part_clearance_mm =
            std::min(st.min_part_clearance_mm, res.part_min);
        note(res.part_min, 0, r, res.worst_capsule, -1);
        if (res.part_min < opt.min_clearance_mm) {
          acc.Add(kCollisionPart, r, i, res.part_min, opt.min_clearance_mm);
        }
      }
      if (res.floor_min < opt.min_clearance_mm) {
        acc.Add(kCollisionFloor, r, i, res.floor_min, opt.min_clearance_mm);
      }
      for (int h = 0; h < res.self_hits; ++h) {
        const PointCollisions::SelfHit& hit = res.self[h];
        acc.Add(kCollisionSelf, r, i, hit.d, opt.min_clearance_mm);
        note(hit.d, 2, r, hit.tool, hit.link);
      }
    }
    if (pc.ra >= 0) {
      note(pc.robots_min, 1, 2, pc.ra, pc.rb);
      if (pc.robots_min < opt.min_clearance_mm) {
        acc.Add(kCollisionRobots, 2, i, pc.robots_min, opt.min_clearance_mm);
      }
    }
    if (!clearance_per_point.empty()) clearance_per_point[k] = pc.point_min;
  }

  if (count > 0) state.prev = block.back();
  rep.points = first + count;
}

FeasibilityReport TrajectoryChecker::Finish() const {
  const State& state = *state_;
  const CellModel& cell = state.cell;
  FeasibilityReport rep = state.rep;
  const Accumulators& acc = state.acc;
  const int min_pair_a = state.min_pair_a;
  const int min_pair_b = state.min_pair_b;
  const int min_pair_robot = state.min_pair_robot;
  const int min_pair_kind = state.min_pair_kind;
  auto capsule_name = [&](int robot, int c) -> std::string {
    const std::string who = kRobotNames[robot];
    if (c < kArmCapsules) return who + "." + kLinkNames[c];
    return who + "." +
           (robot == 0 ? cell.master_tool.name : cell.slave_tool.name) + "[" +
           std::to_string(c - kArmCapsules) + "]";
  };
  if (min_pair_a >= 0) {
    switch (min_pair_kind) {
      case 0:
        rep.min_clearance_pair =
            capsule_name(min_pair_robot, min_pair_a) + "/part";
        break;
      case 1:
        rep.min_clearance_pair =
            capsule_name(0, min_pair_a) + "/" + capsule_name(1, min_pair_b);
        break;
      default:
        rep.min_clearance_pair = capsule_name(min_pair_robot, min_pair_a) +
                                 "/" + capsule_name(min_pair_robot, min_pair_b);
        break;
    }
  }

  for (int c = 0; c < kNumChecks; ++c) {
    for (int r = 0; r < 4; ++r) {
      const Accumulator& a = acc.a[c][r];
      if (a.count == 0) continue;
      Violation v;
      v.check = kCheckNames[c];
      v.robot = kRobotNames[r];
      v.first_index = a.first;
      v.count = a.count;
      v.worst_value = a.worst;
      v.unit = kCheckUnits[c];
      v.limit = a.limit;
      v.message = Message(static_cast<CheckId>(c), r, a);
      rep.violations.push_back(std::move(v));
    }
  }
  return rep;
}

FeasibilityReport CheckTrajectory(const CellModel& cell,
                                  const DualTrajectory& traj,
                                  const CheckOptions& opt,
                                  std::vector<double>* clearance_per_point) {
  TrajectoryChecker checker(cell, traj, opt);
  if (clearance_per_point != nullptr)
    clearance_per_point->assign(traj.points.size(), kBig);
  checker.Check(traj.points, clearance_per_point != nullptr
                                 ? std::span<double>(*clearance_per_point)
                                 : std::span<double>());
  return checker.Finish();
}

}  // namespace utcell::cell
