#include "hw/motion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <random>

#include "engine/core/errors.h"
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

// A copy shares the profile: two copies queried alternately at places far
// apart (a master and a slave one second behind) answer exactly as laws
// queried alone. (Each copy also searches from its own last place, which
// the answers do not show: that is for speed.) A moved-from law keeps its
// profile.
// From any hint, the same index as std::upper_bound: below, between, on and
// above the elements, with repeated values, for an empty range and for NaN
// (no element is above it).
TEST(MotionTest, UpperBoundFromAnyHintIsUpperBound) {
  const std::vector<double> x = {-1.0, 0.0, 0.0, 0.5, 2.0, 2.0, 2.0, 7.25};
  std::vector<double> values = {
      -5.0, -1.0, -0.5, 0.0,  0.25, 0.5,
      1.0,  2.0,  3.0,  7.25, 9.0,  std::numeric_limits<double>::quiet_NaN()};
  for (const double v : x) values.push_back(std::nextafter(v, -1e9));
  for (const double v : values) {
    const auto want = static_cast<std::size_t>(
        std::upper_bound(x.begin(), x.end(), v) - x.begin());
    for (std::size_t hint = 0; hint <= x.size() + 3; ++hint) {
      EXPECT_EQ(UpperBoundFrom(x, v, hint), want) << v << " from " << hint;
    }
  }
  EXPECT_EQ(UpperBoundFrom({}, 1.0, 0), 0u);
  EXPECT_EQ(UpperBoundFrom({}, 1.0, 5), 0u);
}

TEST(MotionTest, CopiesOfATimingLawShareItsProfileAndAnswerAlike) {
  const TimingLaw law(Straight(200.0, 2001, 50.0, 1000.0));
  const TimingLaw ahead = law;
  const TimingLaw behind = law;
  EXPECT_TRUE(ahead.SharesProfileWith(law));
  EXPECT_TRUE(behind.SharesProfileWith(ahead));
  EXPECT_FALSE(
      TimingLaw(Straight(200.0, 2001, 50.0, 1000.0)).SharesProfileWith(law));
  EXPECT_EQ(law.waypoints(), 2001u);
  EXPECT_EQ(TimingLaw().waypoints(), 0u);
  EXPECT_EQ(ahead.duration_s(), law.duration_s());
  const TimingLaw alone(Straight(200.0, 2001, 50.0, 1000.0));
  const TimingLaw alone_behind(Straight(200.0, 2001, 50.0, 1000.0));
  for (double t = 1.0; t < law.duration_s(); t += 0.0137) {
    const double s = ahead.PathAt(t);
    const double s_behind = behind.PathAt(t - 1.0);
    EXPECT_EQ(s, alone.PathAt(t)) << t;
    EXPECT_EQ(s_behind, alone_behind.PathAt(t - 1.0)) << t;
    const ProgramPosition p = ahead.PositionAtPath(s);
    const ProgramPosition q = behind.PositionAtPath(s_behind);
    EXPECT_EQ(p.segment, alone.PositionAtPath(s).segment) << t;
    EXPECT_EQ(q.segment, alone_behind.PositionAtPath(s_behind).segment) << t;
    EXPECT_GT(p.segment, q.segment + 400) << t;  // ~50 mm apart
  }
  TimingLaw from = law;
  const TimingLaw to = std::move(from);
  EXPECT_TRUE(to.SharesProfileWith(law));
  EXPECT_EQ(from.duration_s(), law.duration_s());  // moved from: still whole
  EXPECT_TRUE(law.HasPathOf(Straight(200.0, 2001, 50.0, 1000.0)));
  EXPECT_FALSE(law.HasPathOf(Straight(200.0, 2001, 50.0, 900.0)));
  EXPECT_FALSE(law.HasPathOf(Straight(210.0, 2001, 50.0, 1000.0)));
}

// The motion holds one per plan point for the whole acquisition: no padding
// between the members.
TEST(MotionTest, PlannedPointIsPacked) {
  EXPECT_LE(sizeof(PlannedPoint), 2 * sizeof(Joints) + 3 * sizeof(double) +
                                      sizeof(int) + sizeof(bool) + 3);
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

TEST(MotionTest, PositionerMotionTurnsTheCellAboutTheAxisByMinusTheta) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> mm(-300.0, 300.0), rad(-3.0, 3.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::optional<PositionerAxis> axis = PositionerAxis{};
    axis->X_WA =
        Eigen::Translation3d(mm(rng), mm(rng), mm(rng)) *
        Eigen::AngleAxisd(
            rad(rng), Eigen::Vector3d(mm(rng), mm(rng), mm(rng)).normalized());
    const double a = rad(rng), b = rad(rng);
    const Eigen::Isometry3d T = PositionerMotion(axis, a);
    // Points on the axis stay; others turn by −θ about it (seen from W).
    const Eigen::Vector3d on_axis = axis->X_WA * Eigen::Vector3d(0, 0, mm(rng));
    EXPECT_LT((T * on_axis - on_axis).norm(), 1e-9);
    const Eigen::Vector3d off = axis->X_WA * Eigen::Vector3d(100, 0, 5);
    const Eigen::Vector3d turned =
        axis->X_WA * Eigen::Vector3d(100 * std::cos(a), -100 * std::sin(a), 5);
    EXPECT_LT((T * off - turned).norm(), 1e-9);
    EXPECT_TRUE((PositionerMotion(axis, a) * PositionerMotion(axis, b))
                    .isApprox(PositionerMotion(axis, a + b), 1e-12));
  }
  EXPECT_TRUE(PositionerMotion(std::nullopt, 1.0)
                  .isApprox(Eigen::Isometry3d::Identity()));
  // Without an axis the bases are fixed whatever the angle.
  const PlannedMotion fixed = testing::MakePlan(testing::ScanSpec{});
  EXPECT_TRUE(MasterBase(fixed, 2.0).isApprox(fixed.X_WM));
  EXPECT_TRUE(SlaveBase(fixed, 2.0).isApprox(fixed.X_WS));
  const PlannedMotion turning = testing::MakeTurningPlan(40.0, 0.01, 3);
  EXPECT_TRUE(MasterBase(turning, 0.0).isApprox(turning.X_WM));
  EXPECT_TRUE(
      MasterBase(turning, 0.5)
          .isApprox(PositionerMotion(turning.positioner, 0.5) * turning.X_WM));
  EXPECT_TRUE(
      SlaveBase(turning, 0.5)
          .isApprox(PositionerMotion(turning.positioner, 0.5) * turning.X_WS));
}

TEST(MotionTest, BuildProgramsCarriesThePositionerAsTheMastersExternalAxis) {
  // Still robots, the part turning 0.5 mm of probe arc per point at 40 mm.
  const double r = 40.0, step = 0.5 / r;
  const PlannedMotion plan = testing::MakeTurningPlan(r, step, 21);
  const ProgramPair progs = BuildPrograms(plan);
  ASSERT_EQ(progs.master.external_rad.size(), 21u);
  EXPECT_TRUE(progs.slave.external_rad.empty());
  EXPECT_DOUBLE_EQ(progs.master.external_rad[7], 7 * step);
  // The path parameter is the probe's path on the part: chords of its circle.
  const double chord = 2.0 * r * std::sin(0.5 * step);
  EXPECT_NEAR(progs.master.s_mm[20], 20 * chord, 1e-9);
  EXPECT_EQ(progs.master.s_mm, progs.slave.s_mm);
  EXPECT_EQ(progs.speed_limited_segments, 0);
  // The probe poses on the part follow the angle.
  const Eigen::Vector3d p0 =
      MasterToolPose(plan, plan.points[0].q_master, 0.0).translation();
  const Eigen::Vector3d p1 =
      MasterToolPose(plan, plan.points[0].q_master, 0.3).translation();
  EXPECT_NEAR((p1 - p0).norm(), 2.0 * r * std::sin(0.15), 1e-9);
  // The 0.7° turn between two chords blends at full speed.
  EXPECT_NEAR(progs.master.pass_speed_mm_per_s[10], 50.0, 1e-9);
  // The interpolation along the path, like the joints.
  const TimingLaw law(progs.master);
  EXPECT_NEAR(law.ExternalAtPath(progs.master, 2.5 * chord), 2.5 * step, 1e-12);
  EXPECT_EQ(law.ExternalAtPath(progs.slave, 2.5 * chord), 0.0);

  // 90°/s at 40 mm is 62.8 mm/s: the axis limits 100 mm/s on every segment.
  PlannedMotion fast = plan;
  fast.speed_mm_per_s = 100.0;
  const ProgramPair limited = BuildPrograms(fast);
  EXPECT_EQ(limited.speed_limited_segments, 20);
  EXPECT_NEAR(limited.master.segment_speed_mm_per_s[5],
              0.5 * M_PI * chord / step, 1e-9);
  fast.positioner->max_speed_rad_per_s = 10.0;
  EXPECT_EQ(BuildPrograms(fast).speed_limited_segments, 0);
}

TEST(MotionTest, BuildProgramsChecksThePositioner) {
  const PlannedMotion plan = testing::MakeTurningPlan(40.0, 0.01, 5);
  PlannedMotion no_axis = plan;
  no_axis.positioner.reset();
  try {
    BuildPrograms(no_axis);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "points[1].positioner_rad");
  }
  PlannedMotion beyond = plan;
  beyond.positioner->max_rad = 0.025;
  try {
    BuildPrograms(beyond);
    ADD_FAILURE();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "points[3]");
  }
  PlannedMotion nan = plan;
  nan.points[2].positioner_rad = std::nan("");
  EXPECT_THROW(BuildPrograms(nan), InvalidArgument);
  PlannedMotion bad = plan;
  bad.positioner->max_speed_rad_per_s = 0.0;
  try {
    BuildPrograms(bad);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "positioner.max_speed_rad_per_s");
  }
  bad = plan;
  bad.positioner->X_WA.linear() *= 2.0;
  EXPECT_THROW(BuildPrograms(bad), InvalidArgument);
  bad = plan;
  bad.positioner->min_rad = bad.positioner->max_rad;
  EXPECT_THROW(BuildPrograms(bad), InvalidArgument);
  // A program's external axis needs one value per waypoint.
  MotionProgram p = BuildPrograms(plan).master;
  p.external_rad.pop_back();
  EXPECT_THROW(ValidateProgram(p), InvalidArgument);
}

}  // namespace
}  // namespace utcell::hw
