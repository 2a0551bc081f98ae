#include "hw/motion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/geometry/errors.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

MotionProgram Straight(double length_mm, int points, double v, double a) {
  MotionProgram p;
  for (int i = 0; i < points; ++i) {
    Joints q = Joints::Zero();
    q[0] = 1e-4 * i;
    p.q.push_back(q);
    p.s_mm.push_back(length_mm * i / (points - 1));
    p.pass_speed_mm_per_s.push_back(v);
    if (i + 1 < points) {
      p.segment_speed_mm_per_s.push_back(v);
      p.line_output.push_back(0);
    }
  }
  p.accel_mm_per_s2 = a;
  return p;
}

TEST(MotionTest, TrapezoidDurationOfAStraightLine) {
  // Accelerate to v, cruise, decelerate: T = L / v + v / a.
  for (int points : {2, 3, 41}) {
    const TimingLaw law(Straight(20.0, points, 50.0, 1000.0));
    EXPECT_NEAR(law.duration_s(), 20.0 / 50.0 + 50.0 / 1000.0, 1e-9);
    EXPECT_NEAR(law.SpeedAt(0.5 * law.duration_s()), 50.0, 1e-9);
    EXPECT_NEAR(law.PathAt(law.duration_s()), 20.0, 1e-12);
    EXPECT_NEAR(law.PathAt(0.025), 0.5 * 1000.0 * 0.025 * 0.025, 1e-9);
  }
  // Too short to reach the speed: a triangle, T = 2 √(L / a).
  const TimingLaw tri(Straight(1.0, 5, 50.0, 1000.0));
  EXPECT_NEAR(tri.duration_s(), 2.0 * std::sqrt(1.0 / 1000.0), 1e-9);
}

TEST(MotionTest, ProfileRespectsSpeedAndAccelerationEverywhere) {
  std::mt19937 rng(42);
  std::uniform_real_distribution<double> len(0.05, 3.0), vel(5.0, 80.0);
  MotionProgram p = Straight(1.0, 60, 50.0, 800.0);
  double s = 0.0;
  for (std::size_t i = 0; i < p.q.size(); ++i) {
    p.s_mm[i] = s;
    s += len(rng);
    p.pass_speed_mm_per_s[i] = vel(rng);
    if (i < p.segment_speed_mm_per_s.size())
      p.segment_speed_mm_per_s[i] = vel(rng);
  }
  const TimingLaw law(p);
  const double dt = 1e-4;
  double prev_v = 0.0, prev_s = 0.0;
  for (double t = dt; t < law.duration_s(); t += dt) {
    const double v = law.SpeedAt(t), x = law.PathAt(t);
    EXPECT_LE(std::abs(v - prev_v), 800.0 * dt * (1 + 1e-6) + 1e-9);
    EXPECT_GE(x, prev_s - 1e-12);
    EXPECT_NEAR((x - prev_s) / dt, 0.5 * (v + prev_v), 800.0 * dt);
    const int seg = law.PositionAtPath(x).segment;
    EXPECT_LE(v, p.segment_speed_mm_per_s[seg] + 1e-9);
    prev_v = v;
    prev_s = x;
  }
}

TEST(MotionTest, BuildProgramsFromAPlan) {
  testing::ScanSpec spec;
  spec.length_u_mm = 5.0;
  spec.length_v_mm = 0.5;
  const PlannedMotion plan = testing::MakePlan(spec);
  const ProgramPair progs = BuildPrograms(plan);
  ASSERT_EQ(progs.master.q.size(), plan.points.size());
  EXPECT_EQ(progs.master.s_mm, progs.slave.s_mm);
  // Path parameter = TCP chord length: 0.5 mm steps, 5 mm lines.
  EXPECT_NEAR(progs.master.s_mm[10], 5.0, 1e-6);
  EXPECT_NEAR(progs.master.s_mm.back(), 10.5, 1e-6);
  // Line output: line 0 on its segments, off on the step-over, then line 1.
  EXPECT_EQ(progs.master.line_output[0], 0);
  EXPECT_EQ(progs.master.line_output[10], -1);
  EXPECT_EQ(progs.master.line_output[11], 1);
  // 90° corner, blend limited to half the 0.5 mm segment: √(a · 0.25).
  EXPECT_NEAR(progs.master.pass_speed_mm_per_s[10], std::sqrt(1000.0 * 0.25),
              1e-6);
  EXPECT_DOUBLE_EQ(progs.master.pass_speed_mm_per_s[5], 50.0);
  EXPECT_EQ(progs.master.pass_speed_mm_per_s[0], 0.0);
  EXPECT_EQ(progs.speed_limited_segments, 0);

  PlannedMotion fast = plan;
  fast.speed_mm_per_s = 1e5;  // beyond what the joints allow
  const ProgramPair limited = BuildPrograms(fast);
  EXPECT_GT(limited.speed_limited_segments, 0);
  EXPECT_LT(limited.master.segment_speed_mm_per_s[3], 1e5);
}

TEST(MotionTest, BuildProgramsRejectsBadInput) {
  PlannedMotion plan = testing::MakePlan(testing::ScanSpec{});
  PlannedMotion one = plan;
  one.points.resize(1);
  EXPECT_THROW(BuildPrograms(one), InvalidArgument);
  PlannedMotion bad = plan;
  bad.points[3].q_master[1] = 3.0;  // beyond ±137.5°
  try {
    BuildPrograms(bad);
    ADD_FAILURE();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "points[3]");
  }
  plan.speed_mm_per_s = 0.0;
  EXPECT_THROW(BuildPrograms(plan), InvalidArgument);
}

}  // namespace
}  // namespace utcell::hw
