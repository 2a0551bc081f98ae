#include "hw/rrpr_controller.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::hw {
namespace {

constexpr const char* kJointNames[4] = {"theta1", "theta2", "d3", "theta4"};

void RequireLimits(const RrprAxisLimits& limits) {
  for (int j = 0; j < 4; ++j) {
    if (!(limits.max_speed[j] > 0.0) || !std::isfinite(limits.max_speed[j]) ||
        !(limits.max_accel[j] > 0.0) || !std::isfinite(limits.max_accel[j])) {
      throw InvalidArgument("limits", std::string("the ") + kJointNames[j] +
                                          " speed and acceleration limits "
                                          "must be positive and finite");
    }
  }
}

Joints Padded(const RrprJoints& q) {
  Joints out = Joints::Zero();
  out.head<4>() = q;
  return out;
}

}  // namespace

RrprAxisLimits DefaultRrprAxisLimits() {
  RrprAxisLimits l;
  l.max_speed = {0.5, 1.5, 250.0, 1.5};
  l.max_accel = {2.0, 8.0, 1500.0, 8.0};
  return l;
}

RrprProgram BuildRrprProgram(const RrprModel& model,
                             const RrprAxisLimits& limits,
                             std::span<const RrprJoints> points,
                             double speed_mm_per_s, double accel_mm_per_s2,
                             const RrprControllerSettings& settings) {
  RequirePositive(speed_mm_per_s, "speed_mm_per_s");
  RequirePositive(accel_mm_per_s2, "accel_mm_per_s2");
  RequirePositive(settings.cycle_s, "cycle_s");
  RequireLimits(limits);
  Require(points.size() >= 2, "points",
          [] { return std::string("a program needs at least 2 points"); });
  for (std::size_t i = 0; i < points.size(); ++i) {
    const std::string field = "points[" + std::to_string(i) + "]";
    if (!points[i].allFinite()) {
      throw InvalidArgument(field, "the joints must be finite");
    }
    for (int j = 0; j < 4; ++j) {
      if (points[i][j] < model.lower[j] || points[i][j] > model.upper[j]) {
        throw Infeasible(field, "point " + std::to_string(i) + ": " +
                                    kJointNames[j] + " = " +
                                    FormatNumber(points[i][j]) +
                                    " is outside the joint limits [" +
                                    FormatNumber(model.lower[j]) + ", " +
                                    FormatNumber(model.upper[j]) + "]");
      }
    }
  }
  RrprProgram out;
  MotionProgram& p = out.path;
  std::vector<Eigen::Vector3d> tcp;
  out.waypoint_of_point.resize(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    const Eigen::Vector3d x =
        kinematics::RrprForward(model, points[i]).head<3>();
    if (!p.q.empty() && points[i] == p.q.back().head<4>()) {
      out.waypoint_of_point[i] = static_cast<int>(p.q.size()) - 1;
      continue;  // a repeated point (a segment's end and the next's start)
    }
    if (p.q.empty()) {
      p.s_mm.push_back(0.0);
    } else {
      p.s_mm.push_back(p.s_mm.back() + SegmentLengthMm(tcp.back(), x));
    }
    p.q.push_back(Padded(points[i]));
    tcp.push_back(x);
    out.waypoint_of_point[i] = static_cast<int>(p.q.size()) - 1;
  }
  const std::size_t n = p.q.size();
  Require(n >= 2, "points",
          [] { return std::string("the points do not move the manipulator"); });
  // Per segment the joints' rate along the path (per mm).
  std::vector<RrprJoints> rate(n - 1);
  double accel = accel_mm_per_s2;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double length = p.s_mm[i + 1] - p.s_mm[i];
    rate[i] = (p.q[i + 1] - p.q[i]).head<4>() / length;
    double v = speed_mm_per_s;
    for (int j = 0; j < 4; ++j) {
      const double r = std::abs(rate[i][j]);
      if (r == 0.0) continue;
      v = std::min(v, limits.max_speed[j] / r);
      accel = std::min(accel, 0.5 * limits.max_accel[j] / r);
    }
    if (v < speed_mm_per_s) ++out.speed_limited_segments;
    p.segment_speed_mm_per_s.push_back(v);
    p.line_output.push_back(-1);
  }
  p.pass_speed_mm_per_s.assign(n, 0.0);
  for (std::size_t i = 1; i + 1 < n; ++i) {
    double v =
        std::min(p.segment_speed_mm_per_s[i - 1], p.segment_speed_mm_per_s[i]);
    for (int j = 0; j < 4; ++j) {
      const double turn = std::abs(rate[i][j] - rate[i - 1][j]);
      if (turn > 0.0) {
        v = std::min(v, 0.5 * limits.max_accel[j] * settings.cycle_s / turn);
      }
    }
    p.pass_speed_mm_per_s[i] = v;
  }
  p.accel_mm_per_s2 = accel;
  ValidateProgram(p);
  return out;
}

RrprExecution ExecuteRrprProgram(const RrprModel& model,
                                 const RrprAxisLimits& limits,
                                 const RrprProgram& program,
                                 const RrprControllerSettings& settings) {
  RequirePositive(settings.cycle_s, "cycle_s");
  RequireLimits(limits);
  const TimingLaw law(program.path);
  const MotionProgram& p = program.path;
  std::vector<Eigen::Vector3d> tcp(p.q.size());
  for (std::size_t i = 0; i < p.q.size(); ++i) {
    tcp[i] = kinematics::RrprForward(model, p.q[i].head<4>()).head<3>();
  }
  RrprExecution e;
  e.cycle_s = settings.cycle_s;
  e.duration_s = law.duration_s();
  const auto cycles =
      static_cast<std::int64_t>(std::ceil(e.duration_s / settings.cycle_s));
  e.cycles.reserve(static_cast<std::size_t>(cycles) + 1);
  e.min_singularity_mm = std::numeric_limits<double>::infinity();
  const double dt = settings.cycle_s;
  const double tol = 1.0 + 1e-9;
  for (std::int64_t k = 0; k <= cycles; ++k) {
    RrprCycle c;
    c.t_s = static_cast<double>(k) * dt;
    c.s_mm = law.PathAt(c.t_s);
    c.q = law.JointsAtPath(p, c.s_mm).head<4>();
    c.x = kinematics::RrprForward(model, c.q);
    if (!kinematics::RrprWithinLimits(model, c.q)) {
      throw Infeasible("cycles[" + std::to_string(k) + "]",
                       "the executed joints leave the joint limits at t = " +
                           FormatNumber(c.t_s) + " s");
    }
    const ProgramPosition pos = law.PositionAtPath(c.s_mm);
    const Eigen::Vector3d chord =
        tcp[pos.segment] +
        pos.fraction * (tcp[pos.segment + 1] - tcp[pos.segment]);
    e.max_tracking_error_mm =
        std::max(e.max_tracking_error_mm, (c.x.head<3>() - chord).norm());
    const double sing =
        kinematics::RrprSingularityDistances(model, c.q).min_mm();
    if (sing < e.min_singularity_mm) {
      e.min_singularity_mm = sing;
      e.min_singularity_cycle = static_cast<int>(k);
    }
    if (sing < settings.singularity_margin_mm) ++e.near_singular_cycles;
    const std::size_t m = e.cycles.size();
    if (m >= 1) {
      const RrprJoints v = (c.q - e.cycles[m - 1].q).cwiseAbs() / dt;
      e.max_speed = e.max_speed.cwiseMax(v);
      if ((v.array() > limits.max_speed.array() * tol).any()) {
        ++e.speed_violations;
      }
    }
    if (m >= 2) {
      const RrprJoints a =
          (c.q - 2.0 * e.cycles[m - 1].q + e.cycles[m - 2].q).cwiseAbs() /
          (dt * dt);
      e.max_accel = e.max_accel.cwiseMax(a);
      if ((a.array() > limits.max_accel.array() * tol).any()) {
        ++e.accel_violations;
      }
    }
    e.cycles.push_back(c);
  }
  return e;
}

RrprTriggers TriggerOnPath(const RrprModel& model, const RrprProgram& program,
                           const RrprExecution& execution,
                           std::span<const int> points, double prf_hz) {
  RequirePositive(prf_hz, "prf_hz");
  const auto& cyc = execution.cycles;
  Require(!cyc.empty(), "execution",
          [] { return std::string("the execution has no cycles"); });
  RrprTriggers out;
  out.triggers.reserve(points.size());
  const double min_gap_s = 1.0 / prf_hz;
  double last_pulse_s = -std::numeric_limits<double>::infinity();
  double last_s = -std::numeric_limits<double>::infinity();
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const int point = points[i];
    Require(point >= 0 && static_cast<std::size_t>(point) <
                              program.waypoint_of_point.size(),
            "points", [&] {
              return "point " + std::to_string(point) +
                     " is not a point of the program";
            });
    const double s_trig = program.path.s_mm[program.waypoint_of_point[point]];
    Require(s_trig > last_s, "points", [&] {
      return "the trigger at point " + std::to_string(point) +
             " does not lie beyond the one before it along the path";
    });
    last_s = s_trig;
    while (k + 1 < cyc.size() && cyc[k + 1].s_mm < s_trig) ++k;
    RrprTrigger t;
    t.point = point;
    t.s_mm = s_trig;
    if (s_trig <= cyc[k].s_mm) {  // at the start, before any motion
      t.t_s = cyc[k].t_s;
      t.q = cyc[k].q;
    } else {
      Require(k + 1 < cyc.size(), "points", [&] {
        return "the executed path never reaches point " + std::to_string(point);
      });
      const RrprCycle& a = cyc[k];
      const RrprCycle& b = cyc[k + 1];
      const double f = (s_trig - a.s_mm) / (b.s_mm - a.s_mm);
      t.t_s = a.t_s + f * (b.t_s - a.t_s);
      t.q = a.q + f * (b.q - a.q);
    }
    t.x = kinematics::RrprForward(model, t.q);
    t.fired = t.t_s - last_pulse_s >= min_gap_s;
    if (t.fired) {
      last_pulse_s = t.t_s;
    } else {
      ++out.missed;
    }
    out.triggers.push_back(t);
  }
  return out;
}

}  // namespace utcell::hw
