#include "engine/welds/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

TEST(TrajectoryTest, TrapezoidalProfileRespectsLimitsAndIsConsistent) {
  for (double len : {1.0, 10.0, 500.0}) {
    const TrapezoidalProfile p{len, 50.0, 200.0};
    const double total = ProfileDuration(p);
    double prev_t = -1.0;
    for (double s = 0.0; s <= len; s += len / 200.0) {
      const ProfileState st = ProfileAt(p, s);
      EXPECT_LE(st.speed_mm_per_s, 50.0 + 1e-12);
      EXPECT_LE(std::abs(st.accel_mm_per_s2), 200.0);
      EXPECT_GE(st.time_s, prev_t);
      EXPECT_LE(st.time_s, total + 1e-12);
      prev_t = st.time_s;
      // ds/dt = v by differences of t(s).
      const double h = 1e-6 * len;
      if (s > 2 * h && s < len - 2 * h && st.speed_mm_per_s > 1.0) {
        const double dtds =
            (ProfileAt(p, s + h).time_s - ProfileAt(p, s - h).time_s) / (2 * h);
        EXPECT_NEAR(1.0 / dtds, st.speed_mm_per_s, 1e-4 * st.speed_mm_per_s);
      }
    }
    EXPECT_NEAR(ProfileAt(p, len).time_s, total, 1e-12);
    EXPECT_EQ(ProfileAt(p, len).speed_mm_per_s, 0.0);
  }
  // Long segment: accel 0.25 s, cruise, decel.
  EXPECT_NEAR(ProfileDuration({500.0, 50.0, 200.0}),
              500.0 / 50.0 + 50.0 / 200.0, 1e-12);
}

struct Case {
  const char* name;
  WeldShape weld;
};

std::vector<Case> Cases() {
  return {
      {"circumferential",
       CircumferentialWeld{.radius_mm = 250.0, .z_mm = -400.0}},
      {"longitudinal", LongitudinalWeld{.radius_mm = 200.0,
                                        .azimuth_rad = 0.5,
                                        .z_start_mm = -700.0,
                                        .length_mm = 300.0}},
      {"elbow", ElbowWeld{.radius_mm = 150.0,
                          .bend_radius_mm = 450.0,
                          .z_mm = -300.0,
                          .bend_azimuth_rad = 1.0}},
      {"branch",
       BranchWeld{
           .r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0, .gamma_rad = 0.2}},
  };
}

MotionSpec Meander() {
  MotionSpec m;
  m.type = MotionType::kMeander;
  m.sweep_spacing_mm = 30.0;
  m.sweep_length_mm = 50.0;
  m.sweep_offset_mm = 8.0;
  m.resolution_mm = 2.0;
  m.speed_mm_per_s = 40.0;
  m.accel_mm_per_s2 = 400.0;
  return m;
}

void ExpectKinematicsConsistent(const WeldTrajectory& t, const MotionSpec& m) {
  for (std::size_t i = 0; i < t.points.size(); ++i) {
    const TrajectoryPoint& p = t.points[i];
    ASSERT_LE(p.velocity_mm_per_s.norm(), m.speed_mm_per_s + 1e-9);
    ASSERT_LE(std::abs(p.accel_mm_per_s2), m.accel_mm_per_s2);
    if (i > 0) {
      ASSERT_GE(p.time_s, t.points[i - 1].time_s);
    }
  }
  // Central differences of positions in time at interior points of a segment.
  int checked = 0;
  for (std::size_t i = 1; i + 1 < t.points.size(); ++i) {
    const TrajectoryPoint &a = t.points[i - 1], &p = t.points[i],
                          &b = t.points[i + 1];
    if (a.segment != p.segment || b.segment != p.segment) continue;
    if (a.accel_mm_per_s2 != 0.0 || b.accel_mm_per_s2 != 0.0)
      continue;  // cruise
    const double dt1 = p.time_s - a.time_s, dt2 = b.time_s - p.time_s;
    const Eigen::Vector3d v_fd = (b.position_mm - a.position_mm) / (dt1 + dt2);
    EXPECT_LT((v_fd - p.velocity_mm_per_s).norm(), 1e-2 * m.speed_mm_per_s);
    if (std::abs(dt1 - dt2) < 1e-9) {
      const Eigen::Vector3d a_fd =
          (b.position_mm - 2.0 * p.position_mm + a.position_mm) / (dt1 * dt1);
      EXPECT_LT((a_fd - p.acceleration_mm_per_s2).norm(),
                1e-2 * (1.0 + p.acceleration_mm_per_s2.norm()));
    }
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST(TrajectoryTest, SimpleMotionSamplesTheWeldAtTheResolution) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    MotionSpec m;
    m.resolution_mm = 4.0;
    m.speed_mm_per_s = 30.0;
    m.accel_mm_per_s2 = 300.0;
    const WeldTrajectory t = GenerateWeldTrajectory(
        c.weld, DefaultWeldRange(c.weld), m, Reparametrization::kExact, 100000);
    const Curve weld = WeldCurve(c.weld);
    ASSERT_EQ(t.sweeps.size(), t.points.size());
    for (const SweepStartPoint& s : t.sweeps) {
      EXPECT_LT((weld.eval(s.phi_rad).p - s.position_mm).norm(), 1e-9);
    }
    EXPECT_EQ(
        t.spacing.count,
        static_cast<int>(t.points.size()) - 2 +
            (t.spacing.count + 1 == static_cast<int>(t.points.size()) ? 1 : 0));
    EXPECT_LT(t.spacing.max_abs_mm, 1e-8);
    EXPECT_NEAR(t.spacing.mean_mm, 4.0, 1e-8);
    // The last point closes the weld.
    const WeldRange r = DefaultWeldRange(c.weld);
    EXPECT_LT((t.points.back().position_mm - weld.eval(r.end).p).norm(), 1e-6);
    ExpectKinematicsConsistent(t, m);
  }
}

TEST(TrajectoryTest, MeanderSweepsLieOnTheirCurvesWithExactSpacing) {
  for (const Case& c : Cases()) {
    SCOPED_TRACE(c.name);
    const MotionSpec m = Meander();
    const WeldTrajectory t = GenerateWeldTrajectory(
        c.weld, DefaultWeldRange(c.weld), m, Reparametrization::kExact, 100000);
    EXPECT_GT(t.sweeps.size(), 5u);
    EXPECT_LT(t.spacing.max_abs_mm, 1e-6);
    EXPECT_LT(t.offset.max_abs_mm, 1e-6);
    EXPECT_LT(t.length.max_abs_mm, 1e-6);
    // Each sweep point lies on the sweep curve of its sweep, spaced by N.
    const Curve weld = WeldCurve(c.weld);
    for (std::size_t k = 0; k < t.sweeps.size(); ++k) {
      const SweepStartPoint& s = t.sweeps[k];
      EXPECT_LT((weld.eval(s.phi_rad).p - s.position_mm).norm(), 1e-9);
      const Curve sweep = SweepCurve(c.weld, s.phi_rad);
      const double v0 = SweepStart(c.weld, s.phi_rad);
      const double vc = AdvanceByArcLength(sweep, v0, m.sweep_offset_mm, 1.0,
                                           Reparametrization::kExact);
      const double ve = AdvanceByArcLength(sweep, vc, m.sweep_length_mm, 1.0,
                                           Reparametrization::kExact);
      std::size_t i = static_cast<std::size_t>(s.index);
      const int seg = t.points[i].segment;
      std::vector<Eigen::Vector3d> pts;
      while (i < t.points.size() && t.points[i].segment == seg) {
        EXPECT_EQ(t.points[i].kind, SegmentKind::kSweep);
        pts.push_back(t.points[i++].position_mm);
      }
      ASSERT_EQ(pts.size(), 26u);  // 50 mm at 2 mm
      const bool reverse = (k % 2) == 1;
      const Eigen::Vector3d start = sweep.eval(vc).p, end = sweep.eval(ve).p;
      EXPECT_LT((pts.front() - (reverse ? end : start)).norm(), 1e-6);
      EXPECT_LT((pts.back() - (reverse ? start : end)).norm(), 1e-6);
      for (std::size_t j = 0; j + 1 < pts.size(); ++j) {
        // Chord ≤ arc = N, and close to it on these gently curved sweeps.
        const double chord = (pts[j + 1] - pts[j]).norm();
        EXPECT_LE(chord, 2.0 + 1e-9);
        EXPECT_GT(chord, 2.0 - 1e-3);
      }
    }
    ExpectKinematicsConsistent(t, m);
  }
}

TEST(TrajectoryTest, InvalidMotionIsRejectedWithItsField) {
  const WeldShape w = CircumferentialWeld{.radius_mm = 250.0, .z_mm = -400.0};
  MotionSpec m = Meander();
  m.sweep_spacing_mm = 0.0;
  try {
    GenerateWeldTrajectory(w, DefaultWeldRange(w), m, Reparametrization::kExact,
                           1000);
    FAIL();
  } catch (const utcell::InvalidArgument& e) {
    EXPECT_EQ(e.field(), "motion.sweep_spacing_mm");
  }
  m = Meander();
  m.sweep_offset_mm = -5.0;  // fine across a circumferential weld
  EXPECT_NO_THROW(GenerateWeldTrajectory(w, DefaultWeldRange(w), m,
                                         Reparametrization::kExact, 100000));
  const WeldShape b =
      BranchWeld{.r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0};
  EXPECT_THROW(GenerateWeldTrajectory(b, DefaultWeldRange(b), m,
                                      Reparametrization::kExact, 100000),
               utcell::InvalidArgument);
  m = Meander();
  EXPECT_THROW(GenerateWeldTrajectory(w, DefaultWeldRange(w), m,
                                      Reparametrization::kExact, 50),
               utcell::InvalidArgument);
}

}  // namespace
}  // namespace utcell::welds
