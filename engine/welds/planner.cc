#include "engine/welds/planner.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

using kinematics::RrprIkResult;
using kinematics::RrprJoints;
using kinematics::RrprModel;
using kinematics::RrprTask;

constexpr double kPi = 3.14159265358979323846;

double Unwrap(double value, double previous) {
  return previous + std::remainder(value - previous, 2.0 * kPi);
}

std::string PointField(std::size_t i) {
  return "points[" + std::to_string(i) + "]";
}

// φ(s) derivatives along each segment by 3-point finite differences on the
// (non-uniform) samples; segment ends take their neighbour's values.
void OrientationRates(const std::vector<TrajectoryPoint>& pts,
                      std::vector<WeldPlanPoint>& plan) {
  const std::size_t n = pts.size();
  std::size_t begin = 0;
  while (begin < n) {
    std::size_t end = begin;
    while (end + 1 < n && pts[end + 1].segment == pts[begin].segment) ++end;
    const std::size_t m = end - begin + 1;
    auto phi = [&](std::size_t k) { return plan[begin + k].x(3); };
    auto s = [&](std::size_t k) { return pts[begin + k].s_mm; };
    std::vector<double> d1(m, 0.0), d2(m, 0.0);
    if (m == 2) {
      const double h = s(1) - s(0);
      if (h > 0.0) d1[0] = d1[1] = (phi(1) - phi(0)) / h;
    }
    for (std::size_t k = 1; k + 1 < m; ++k) {
      const double h1 = s(k) - s(k - 1), h2 = s(k + 1) - s(k);
      if (!(h1 > 0.0 && h2 > 0.0)) continue;
      d1[k] = -h2 / (h1 * (h1 + h2)) * phi(k - 1) +
              (h2 - h1) / (h1 * h2) * phi(k) +
              h1 / (h2 * (h1 + h2)) * phi(k + 1);
      d2[k] = 2.0 * (phi(k - 1) / (h1 * (h1 + h2)) - phi(k) / (h1 * h2) +
                     phi(k + 1) / (h2 * (h1 + h2)));
    }
    if (m >= 3) {
      d1[0] = d1[1];
      d2[0] = d2[1];
      d1[m - 1] = d1[m - 2];
      d2[m - 1] = d2[m - 2];
    }
    for (std::size_t k = 0; k < m; ++k) {
      const TrajectoryPoint& p = pts[begin + k];
      WeldPlanPoint& w = plan[begin + k];
      w.xd(3) = d1[k] * p.speed_mm_per_s;
      w.xdd(3) = d2[k] * p.speed_mm_per_s * p.speed_mm_per_s +
                 d1[k] * p.accel_mm_per_s2;
    }
    begin = end + 1;
  }
}

}  // namespace

double ProbePhiForNormal(double theta1_rad, const Eigen::Vector3d& normal) {
  const double nr =
      normal.x() * std::cos(theta1_rad) + normal.y() * std::sin(theta1_rad);
  // y_E = −sin φ·e_r − cos φ·e_z ∥ (nr, nz).
  return std::atan2(-nr, -normal.z());
}

double Theta1ForPosition(const RrprModel& model, const Eigen::Vector3d& p) {
  const double zk = model.design.zk_mm;
  const double rho =
      std::sqrt(std::max(0.0, p.x() * p.x() + p.y() * p.y() - zk * zk));
  return std::atan2(p.y() * rho - p.x() * zk, p.x() * rho + p.y() * zk);
}

WeldPlan PlanWeld(const WeldPlanRequest& req) {
  if (!(req.singularity_margin_mm >= 0.0)) {
    throw utcell::InvalidArgument("singularity_margin_mm",
                                  "singularity_margin_mm must be >= 0");
  }
  if (req.max_points == 0) {
    throw utcell::InvalidArgument("max_points", "max_points must be positive");
  }
  ValidateWeld(req.weld);
  const WeldRange range = req.range ? *req.range : DefaultWeldRange(req.weld);
  WeldPlan out;
  out.trajectory = GenerateWeldTrajectory(req.weld, range, req.motion,
                                          req.method, req.max_points);
  const std::vector<TrajectoryPoint>& pts = out.trajectory.points;
  const RrprModel& model = req.manipulator;
  out.plan.resize(pts.size());

  // Pass 1: task coordinates with a continuous φ.
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const TrajectoryPoint& p = pts[i];
    WeldPlanPoint& w = out.plan[i];
    const double t1 = Theta1ForPosition(model, p.position_mm);
    double phi = ProbePhiForNormal(t1, p.normal);
    if (i > 0) phi = Unwrap(phi, out.plan[i - 1].x(3));
    w.x << p.position_mm, phi;
    w.xd.head<3>() = p.velocity_mm_per_s;
    w.xdd.head<3>() = p.acceleration_mm_per_s2;
  }
  OrientationRates(pts, out.plan);

  // Pass 2: joints, limits, singularity margin, joint rates.
  SingularitySummary& sing = out.singularity;
  sing.min_mm = sing.min_rho_mm = sing.min_d3_mm = sing.min_type1_task_mm =
      sing.min_type2_task_mm = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    WeldPlanPoint& w = out.plan[i];
    const std::string field = PointField(i);
    RrprJoints q = kinematics::RrprInverseOrThrow(model, w.x, field);
    if (i > 0) {
      const RrprJoints& prev = out.plan[i - 1].q;
      q(0) = Unwrap(q(0), prev(0));
      q(1) = Unwrap(q(1), prev(1));
      q(3) = Unwrap(q(3), prev(3));
    }
    if (!kinematics::RrprWithinLimits(model, q)) {
      std::ostringstream os;
      os << "point " << i << " needs joints (theta1 " << q(0) << " rad, theta2 "
         << q(1) << " rad, d3 " << q(2) << " mm, theta4 " << q(3)
         << " rad) outside the joint limits; move the manipulator or change "
            "its "
            "design";
      throw utcell::Infeasible(field, os.str());
    }
    const kinematics::RrprSingularityDistance d =
        kinematics::RrprSingularityDistances(model, q);
    w.singularity_mm = d.min_mm();
    if (w.singularity_mm < req.singularity_margin_mm) {
      std::ostringstream os;
      os << "point " << i << " is " << w.singularity_mm
         << " mm from a singularity (|rho| " << d.rho_mm << " mm, |d3| "
         << d.d3_mm << " mm), inside the margin of "
         << req.singularity_margin_mm
         << " mm; move the manipulator or change its design";
      throw utcell::Infeasible(field, os.str());
    }
    if (w.singularity_mm < sing.min_mm) {
      sing.min_mm = w.singularity_mm;
      sing.min_index = static_cast<int>(i);
    }
    sing.min_rho_mm = std::min(sing.min_rho_mm, d.rho_mm);
    sing.min_d3_mm = std::min(sing.min_d3_mm, d.d3_mm);
    sing.min_type1_task_mm = std::min(sing.min_type1_task_mm, d.type1_task_mm);
    sing.min_type2_task_mm = std::min(sing.min_type2_task_mm, d.type2_task_mm);
    w.q = q;
    w.qd = kinematics::RrprJointVelocity(model, q, w.xd, field);
    w.qdd = kinematics::RrprJointAcceleration(model, q, w.qd, w.xdd, field);
  }

  ArcLengthErrorReport e = out.trajectory.spacing;
  for (const ArcLengthErrorReport* r :
       {&out.trajectory.offset, &out.trajectory.length}) {
    if (r->count == 0) continue;
    e.max_abs_mm = std::max(e.max_abs_mm, r->max_abs_mm);
    e.max_rel_percent = std::max(e.max_rel_percent, r->max_rel_percent);
  }
  out.arc_length_error = e;
  return out;
}

BranchWeld SeedExampleBranchWeld() {
  return {.r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0, .gamma_rad = 0.0};
}

MotionSpec SeedExampleMeander() {
  MotionSpec m;
  m.type = MotionType::kMeander;
  m.sweep_spacing_mm = 30.0;
  m.sweep_offset_mm = 10.0;
  m.sweep_length_mm = 60.0;
  m.resolution_mm = 6.0;
  m.speed_mm_per_s = 50.0;
  m.accel_mm_per_s2 = 500.0;
  return m;
}

RrprModel DefaultRrprModel() {
  RrprModel m;
  // a1, a4: DesignSearch(seed meander, exact, a1 ∈ [0, 800], a4 ∈ [0, 300],
  // step 20 mm), verified by planner_test.cc (DefaultDesignIsTheSearchOptimum).
  m.design = {.a1_mm = 420.0,
              .a4_mm = 180.0,
              .xk_mm = 0.0,
              .yk_mm = 80.0,
              .zk_mm = 0.0,
              .phik_rad = 0.0};
  // θ2, θ4 ±2π: along the seed's weld θ4 stays near ±π, and a joint that is
  // continuous through ±π must not be cut there.
  m.lower = {-4.0 * kPi, -2.0 * kPi, 0.0, -2.0 * kPi};
  m.upper = {4.0 * kPi, 2.0 * kPi, 900.0, 2.0 * kPi};
  return m;
}

DesignSearchResult DesignSearch(const WeldTrajectory& traj,
                                const RrprModel& base, double a1_lo,
                                double a1_hi, double a4_lo, double a4_hi,
                                double step_mm) {
  if (!(step_mm > 0.0) || a1_hi < a1_lo || a4_hi < a4_lo) {
    throw utcell::InvalidArgument(
        "step_mm", "the search grid needs step > 0 and lo <= hi");
  }
  DesignSearchResult best{base, -std::numeric_limits<double>::infinity()};
  double best_stroke = -std::numeric_limits<double>::infinity();
  // The wanted φ per point depends on θ1, which depends only on zk: fixed here.
  std::vector<RrprTask> targets(traj.points.size());
  for (std::size_t i = 0; i < traj.points.size(); ++i) {
    const TrajectoryPoint& p = traj.points[i];
    const double t1 = Theta1ForPosition(base, p.position_mm);
    targets[i] << p.position_mm, ProbePhiForNormal(t1, p.normal);
  }
  for (double a1 = a1_lo; a1 <= a1_hi + 1e-9; a1 += step_mm) {
    for (double a4 = a4_lo; a4 <= a4_hi + 1e-9; a4 += step_mm) {
      RrprModel m = base;
      m.design.a1_mm = a1;
      m.design.a4_mm = a4;
      double score = std::numeric_limits<double>::infinity();
      double stroke = std::numeric_limits<double>::infinity();
      for (const RrprTask& x : targets) {
        const RrprIkResult r = kinematics::RrprInverse(m, x);
        if (r.status != RrprIkResult::Status::kOk ||
            !kinematics::RrprWithinLimits(m, r.q)) {
          score = -std::numeric_limits<double>::infinity();
          break;
        }
        const double rho = std::abs(kinematics::RrprRho(m, r.q));
        const double st = std::min(r.q(2), m.upper(2) - r.q(2));
        score = std::min({score, rho, st});
        stroke = std::min(stroke, st);
      }
      // Ties on the score (ρ bounds it on most of the grid) go to the design
      // that keeps d3 furthest from both ends of its stroke.
      if (score > best.score_mm + 1e-9 ||
          (score > best.score_mm - 1e-9 && stroke > best_stroke + 1e-9)) {
        best = {m, score};
        best_stroke = stroke;
      }
    }
  }
  return best;
}

}  // namespace utcell::welds
