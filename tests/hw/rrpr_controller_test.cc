#include "hw/rrpr_controller.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "engine/core/errors.h"
#include "engine/welds/planner.h"

namespace utcell::hw {
namespace {

RrprModel Model() {
  RrprModel m;
  m.design = {.a1_mm = 420.0, .a4_mm = 180.0, .yk_mm = 80.0};
  m.upper[2] = 900.0;
  return m;
}

// d3 alone from 300 mm by `length_mm`: the probe point moves on a straight
// line at unit rate (∂X/∂d3 = (s2·c1, s2·s1, c2)), so the path parameter is
// d3's travel.
std::vector<RrprJoints> D3Move(double length_mm) {
  return {RrprJoints(0.0, 0.5, 300.0, 0.3),
          RrprJoints(0.0, 0.5, 300.0 + length_mm, 0.3)};
}

// A curve that moves all four joints, 61 points.
std::vector<RrprJoints> Curve() {
  std::vector<RrprJoints> q;
  for (int i = 0; i <= 60; ++i) {
    q.emplace_back(0.002 * i, 0.5 + 0.01 * std::sin(i / 5.0), 300.0 + 2.0 * i,
                   0.3 + 0.02 * i);
  }
  return q;
}

TEST(RrprControllerTest, TimeLawOfAStraightMoveIsTheHandTrapezoid) {
  const RrprModel model = Model();
  const RrprAxisLimits limits = DefaultRrprAxisLimits();
  const auto q = D3Move(100.0);
  const RrprProgram p = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  ASSERT_EQ(p.path.s_mm.size(), 2u);
  EXPECT_NEAR(p.path.s_mm[1], 100.0, 1e-9);
  EXPECT_EQ(p.speed_limited_segments, 0);
  const RrprExecution e = ExecuteRrprProgram(model, limits, p);
  // 0.1 s up to 50 mm/s over 2.5 mm, 95 mm at 50 mm/s, 0.1 s down.
  EXPECT_NEAR(e.duration_s, 2.1, 1e-12);
  EXPECT_EQ(e.cycles.size(), 526u);  // k = 0 … ceil(2.1 / 0.004)
  // Cycle 12 (t = 0.048 s) is accelerating: s = ½·500·0.048².
  EXPECT_NEAR(e.cycles[12].s_mm, 0.5 * 500.0 * 0.048 * 0.048, 1e-12);
  EXPECT_NEAR(e.cycles[12].q[2], 300.0 + 0.576, 1e-12);
  // Cycle 300 (t = 1.2 s) cruises: s = 2.5 + 50·1.1.
  EXPECT_NEAR(e.cycles[300].s_mm, 57.5, 1e-9);
  EXPECT_NEAR(e.cycles.back().s_mm, 100.0, 1e-9);
  EXPECT_NEAR(e.max_speed[2], 50.0, 1e-9);
  EXPECT_EQ(e.max_speed[0], 0.0);
  EXPECT_NEAR(e.max_tracking_error_mm, 0.0, 1e-9);
}

TEST(RrprControllerTest, JointLimitsLowerTheTrapezoidAsByHand) {
  const RrprModel model = Model();
  RrprAxisLimits slow = DefaultRrprAxisLimits();
  slow.max_speed[2] = 20.0;
  const RrprProgram ps =
      BuildRrprProgram(model, slow, D3Move(100.0), 50.0, 500.0);
  EXPECT_EQ(ps.speed_limited_segments, 1);
  // 0.04 s up to 20 mm/s over 0.4 mm, 99.2 mm at 20 mm/s, 0.04 s down.
  EXPECT_NEAR(ExecuteRrprProgram(model, slow, ps).duration_s, 5.04, 1e-12);

  RrprAxisLimits weak = DefaultRrprAxisLimits();
  weak.max_accel[2] = 200.0;  // half of it along a segment: 100 mm/s²
  const RrprProgram pw =
      BuildRrprProgram(model, weak, D3Move(100.0), 50.0, 500.0);
  EXPECT_DOUBLE_EQ(pw.path.accel_mm_per_s2, 100.0);
  // 0.5 s up over 12.5 mm, 75 mm at 50 mm/s, 0.5 s down.
  const RrprExecution e = ExecuteRrprProgram(model, weak, pw);
  EXPECT_NEAR(e.duration_s, 2.5, 1e-12);
  EXPECT_LE(e.max_accel[2], 200.0);
  EXPECT_EQ(e.accel_violations, 0);
}

TEST(RrprControllerTest, JointSpeedsAndAccelerationsStayWithinTheLimits) {
  const RrprModel model = Model();
  RrprAxisLimits limits = DefaultRrprAxisLimits();
  limits.max_speed[3] = 0.1;  // θ4 limits several segments
  limits.max_accel[1] = 0.5;
  const auto q = Curve();
  const RrprProgram p = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  EXPECT_GT(p.speed_limited_segments, 0);
  const RrprExecution e = ExecuteRrprProgram(model, limits, p);
  EXPECT_EQ(e.speed_violations, 0);
  EXPECT_EQ(e.accel_violations, 0);
  for (std::size_t k = 1; k < e.cycles.size(); ++k) {
    const RrprJoints v =
        (e.cycles[k].q - e.cycles[k - 1].q).cwiseAbs() / e.cycle_s;
    for (int j = 0; j < 4; ++j) {
      ASSERT_LE(v[j], limits.max_speed[j] * (1.0 + 1e-9))
          << "cycle " << k << " joint " << j;
    }
  }
  // The limit is reached, not merely respected by a slow law.
  EXPECT_GT(e.max_speed[3], 0.95 * limits.max_speed[3]);
}

TEST(RrprControllerTest, TriggersFallOnThePlannedPointsWithinTheBound) {
  const RrprModel model = Model();
  const RrprAxisLimits limits = DefaultRrprAxisLimits();
  const auto q = Curve();
  const RrprProgram p = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  const RrprExecution e = ExecuteRrprProgram(model, limits, p);
  double ds_cycle = 0.0;
  for (std::size_t k = 1; k < e.cycles.size(); ++k) {
    ds_cycle = std::max(ds_cycle, e.cycles[k].s_mm - e.cycles[k - 1].s_mm);
  }
  std::vector<int> points(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) points[i] = static_cast<int>(i);
  const RrprTriggers t = TriggerOnPath(model, p, e, points, 5000.0);
  ASSERT_EQ(t.triggers.size(), q.size());
  EXPECT_EQ(t.missed, 0);
  const auto& s = p.path.s_mm;
  for (std::size_t i = 1; i + 1 < q.size(); ++i) {
    const RrprTrigger& tr = t.triggers[i];
    EXPECT_TRUE(tr.fired);
    EXPECT_DOUBLE_EQ(tr.s_mm, s[i]);
    const RrprJoints in = (q[i] - q[i - 1]) / (s[i] - s[i - 1]);
    const RrprJoints out = (q[i + 1] - q[i]) / (s[i + 1] - s[i]);
    for (int j = 0; j < 4; ++j) {
      const double bound = ds_cycle / 4.0 * std::abs(out[j] - in[j]) + 1e-12;
      EXPECT_LE(std::abs(tr.q[j] - q[i][j]), bound)
          << "point " << i << " joint " << j;
    }
    EXPECT_GT(tr.t_s, t.triggers[i - 1].t_s);
  }
  // The ends: at rest, exactly.
  EXPECT_EQ(t.triggers.front().q, q.front());
  EXPECT_NEAR((t.triggers.back().q - q.back()).norm(), 0.0, 1e-9);
}

TEST(RrprControllerTest, TriggersThePrfCannotKeepUpWithAreMissed) {
  const RrprModel model = Model();
  const RrprAxisLimits limits = DefaultRrprAxisLimits();
  const auto q = Curve();
  const RrprProgram p = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  const RrprExecution e = ExecuteRrprProgram(model, limits, p);
  std::vector<int> points(q.size());
  for (std::size_t i = 0; i < q.size(); ++i) points[i] = static_cast<int>(i);
  const double prf_hz = 10.0;
  const RrprTriggers t = TriggerOnPath(model, p, e, points, prf_hz);
  EXPECT_GT(t.missed, 0);
  double last = -1e9;
  int missed = 0;
  for (const RrprTrigger& tr : t.triggers) {
    if (tr.fired) {
      EXPECT_GE(tr.t_s - last, 1.0 / prf_hz);
      last = tr.t_s;
    } else {
      EXPECT_LT(tr.t_s - last, 1.0 / prf_hz);
      ++missed;
    }
  }
  EXPECT_EQ(missed, t.missed);
}

TEST(RrprControllerTest, APointBeyondAJointLimitIsRefusedByName) {
  const RrprModel model = Model();
  auto q = Curve();
  q[7][2] = 950.0;  // d3 beyond its 900 mm stroke
  try {
    BuildRrprProgram(model, DefaultRrprAxisLimits(), q, 50.0, 500.0);
    FAIL() << "accepted";
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "points[7]");
    EXPECT_NE(std::string(e.what()).find("d3 = 950"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(
      BuildRrprProgram(model, DefaultRrprAxisLimits(), Curve(), -1.0, 500.0),
      InvalidArgument);
}

TEST(RrprControllerTest, TheSingularityMarginIsFlaggedAlongTheExecutedPath) {
  const RrprModel model = Model();
  const RrprAxisLimits limits = DefaultRrprAxisLimits();
  // d3 from 300 down to 10 mm: |d3| is the nearer factor of det J.
  const std::vector<RrprJoints> q = {RrprJoints(0.0, 0.5, 300.0, 0.3),
                                     RrprJoints(0.0, 0.5, 10.0, 0.3)};
  const RrprProgram p = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  const RrprExecution e = ExecuteRrprProgram(model, limits, p);
  EXPECT_NEAR(e.min_singularity_mm, 10.0, 1e-9);
  EXPECT_EQ(e.min_singularity_cycle, static_cast<int>(e.cycles.size()) - 1);
  int below = 0;
  for (const RrprCycle& c : e.cycles) below += c.q[2] < 20.0 ? 1 : 0;
  EXPECT_GT(below, 0);
  EXPECT_EQ(e.near_singular_cycles, below);
}

TEST(RrprControllerTest, ExecutionIsBitForBitDeterministic) {
  const RrprModel model = Model();
  const RrprAxisLimits limits = DefaultRrprAxisLimits();
  const auto q = Curve();
  const RrprProgram p1 = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  const RrprProgram p2 = BuildRrprProgram(model, limits, q, 50.0, 500.0);
  const RrprExecution a = ExecuteRrprProgram(model, limits, p1);
  const RrprExecution b = ExecuteRrprProgram(model, limits, p2);
  ASSERT_EQ(a.cycles.size(), b.cycles.size());
  EXPECT_EQ(std::memcmp(a.cycles.data(), b.cycles.data(),
                        a.cycles.size() * sizeof(RrprCycle)),
            0);
  EXPECT_EQ(std::memcmp(&a.max_tracking_error_mm, &b.max_tracking_error_mm,
                        sizeof(double)),
            0);
}

TEST(RrprControllerTest, TheSeedMeanderRunsWithinTheLimitsAndTriggersOnIt) {
  welds::WeldPlanRequest req;
  req.weld = welds::SeedExampleBranchWeld();
  req.motion = welds::SeedExampleMeander();
  req.manipulator = welds::DefaultRrprModel();
  const welds::WeldPlan plan = welds::PlanWeld(req);
  std::vector<RrprJoints> q;
  for (const welds::WeldPlanPoint& w : plan.plan) q.push_back(w.q);
  const RrprAxisLimits limits = DefaultRrprAxisLimits();
  const RrprProgram p =
      BuildRrprProgram(req.manipulator, limits, q, req.motion.speed_mm_per_s,
                       req.motion.accel_mm_per_s2);
  const RrprExecution e = ExecuteRrprProgram(req.manipulator, limits, p);
  EXPECT_EQ(e.speed_violations, 0);
  EXPECT_EQ(e.accel_violations, 0);
  EXPECT_EQ(e.near_singular_cycles, 0);
  EXPECT_GE(e.min_singularity_mm, plan.singularity.min_mm - 1e-9);
  std::vector<int> points;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (i == 0 || p.waypoint_of_point[i] != p.waypoint_of_point[i - 1]) {
      points.push_back(static_cast<int>(i));
    }
  }
  const RrprTriggers t = TriggerOnPath(req.manipulator, p, e, points, 5000.0);
  EXPECT_EQ(t.missed, 0);
  double worst_mm = 0.0;
  for (const RrprTrigger& tr : t.triggers) {
    worst_mm = std::max(
        worst_mm, (tr.x.head<3>() - plan.plan[tr.point].x.head<3>()).norm());
  }
  EXPECT_LT(worst_mm, 0.05);
  RecordProperty("duration_s", std::to_string(e.duration_s));
  RecordProperty("max_tracking_error_mm",
                 std::to_string(e.max_tracking_error_mm));
  RecordProperty("max_trigger_error_mm", std::to_string(worst_mm));
  std::printf(
      "seed meander: %zu points, %d speed-limited segments, "
      "duration %.3f s (plan %.3f s), max tracking %.4g mm, "
      "max trigger error %.4g mm, accel %.1f mm/s2, min sing %.1f mm\n",
      q.size(), p.speed_limited_segments, e.duration_s,
      plan.trajectory.points.back().time_s, e.max_tracking_error_mm, worst_mm,
      p.path.accel_mm_per_s2, e.min_singularity_mm);
}

}  // namespace
}  // namespace utcell::hw
