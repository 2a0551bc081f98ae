#include "engine/welds/weld_plan_scan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <utility>
#include <vector>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

WeldPart SeedBranch() {
  WeldPart part;
  part.shape = SeedExampleBranchWeld();
  part.wall_mm = 15.0;
  part.material = *FindWallMaterial("steel");
  part.bead.cap_width_mm = 24.0;
  return part;
}

WeldPlanRequest Request() {
  WeldPlanRequest r;
  r.range = WeldRange{0.30, 0.50, false};
  r.motion.type = MotionType::kMeander;
  r.motion.sweep_spacing_mm = 2.0;
  r.motion.sweep_offset_mm = 14.0;
  r.motion.sweep_length_mm = 24.0;
  r.motion.resolution_mm = 1.0;
  r.method = Reparametrization::kExact;
  r.manipulator = DefaultRrprModel();
  return r;
}

TEST(WeldPlanScanTest, TheSeedsMeanderIsTheScansRasterWithJoints) {
  const WeldGeometry g(SeedBranch());
  const PlannedWeldScan p = PlanWeldScan(g, Request(), WeldScanSpec{});
  // welds/plan's sweep points and the weld coordinates agree: two separate
  // computations of the same curves.
  EXPECT_LT(p.max_grid_error_mm, 1e-6);
  EXPECT_NEAR(p.spec.y_near_mm, 14.0, 0);
  EXPECT_NEAR(p.spec.y_far_mm, 38.0, 0);
  const int ny = 25;
  const int ns = static_cast<int>(p.plan.trajectory.sweeps.size());
  EXPECT_EQ(p.joints.size(), static_cast<std::size_t>(ns * ny));
  EXPECT_GT(ns, 30);
  const kinematics::RrprModel model = DefaultRrprModel();
  for (std::size_t r = 0; r < p.joints.size(); ++r) {
    EXPECT_GE(p.singularity_mm[r], Request().singularity_margin_mm);
    for (int a = 0; a < 4; ++a) {
      EXPECT_GE(p.joints[r][a], model.lower[a]);
      EXPECT_LE(p.joints[r][a], model.upper[a]);
    }
  }
  // Record (i, j) of an odd sweep is the point traversed j-th from its far
  // end.
  EXPECT_EQ(p.point[1 * ny + (ny - 1)], p.plan.trajectory.sweeps[1].index);
}

TEST(WeldPlanScanTest, ScanOnThePlannedRasterTagsRecordsAndFindsTheFbh) {
  WeldPart part = SeedBranch();
  const WeldGeometry bare(part);
  const PlannedWeldScan p = PlanWeldScan(bare, Request(), WeldScanSpec{});
  const double s_hole = p.spec.s_begin_mm + 31.0;
  // A flat-bottom hole facing the beam (a hole along the weld would be seen
  // obliquely here, where the sweep ellipses cross the weld at an angle, and
  // its echo would go elsewhere).
  part.defects = {{"fbh", s_hole, 4.0, 8.0,
                   FlatBottomHole{.diameter_mm = 2.0, .tilt_deg = 60.0}}};
  const WeldGeometry g(part);
  ValidateDefects(g);
  const ultrasound::AngleBeam beam(ultrasound::AngleBeamProbe{},
                                   ultrasound::Solid{});
  ultrasound::AscanSettings s;
  s.sample_rate_mhz = 50.0;
  s.start_delay_us = 5.0;
  s.record_length_us = 75.0;
  const DacCurve dac = CalibrateDac(beam, CalibrationBlock{}, s);
  s.gain_db = dac.reference_gain_db - 12.0;
  const ultrasound::AscanSynthesizer synth(s, {5.0, 0.6});
  const EchoModel model(WallOf(g), beam,
                        DiscretizeDefects(g, beam.wavelength_mm() / 4, 100000),
                        EchoOptions{});
  std::size_t tagged = 0;
  const WeldScanResult r = ScanWeld(
      g, model, synth, dac, p.spec,
      [&](const ProbePose& pose, std::uint64_t index,
          std::span<const std::int16_t>) {
        // The record's pose is its planned point's, joints beside.
        const Eigen::Vector3d planned =
            p.plan.trajectory.points[p.point[index]].position_mm;
        EXPECT_LT((planned - g.Frame(pose.s_mm, pose.y_mm).p).norm(), 1e-6);
        tagged += p.joints[index].allFinite() ? 1 : 0;
      });
  EXPECT_EQ(tagged, p.joints.size());
  ASSERT_EQ(r.indications.size(), 1u);
  EXPECT_NEAR(r.indications[0].s_mm, s_hole, 1.0);
  EXPECT_NEAR(r.indications[0].y_mm, 4.0, 1.0);
  EXPECT_NEAR(r.indications[0].d_mm, 8.0, 1.0);

  // The same poses given explicitly (as the executed ones are): the same
  // bits; a pose count other than the records' is refused.
  std::vector<ProbePose> grid;
  for (int i = 0; i < r.s_count; ++i) {
    for (int j = 0; j < r.y_count; ++j) {
      grid.push_back({p.spec.s_begin_mm + i * p.spec.s_step_mm,
                      p.spec.y_near_mm + j * p.spec.y_step_mm, 1});
    }
  }
  const WeldScanResult again = ScanWeld(g, model, synth, dac, p.spec, {}, grid);
  EXPECT_EQ(again.top_db, r.top_db);
  EXPECT_EQ(again.side_db, r.side_db);
  ASSERT_EQ(again.indications.size(), 1u);
  EXPECT_EQ(again.indications[0].s_mm, r.indications[0].s_mm);
  EXPECT_EQ(again.indications[0].y_mm, r.indications[0].y_mm);
  grid.pop_back();
  EXPECT_THROW(ScanWeld(g, model, synth, dac, p.spec, {}, grid),
               InvalidArgument);
}

TEST(WeldPlanScanTest, WeldCoordinatesOfAPositionNearTheGrid) {
  const WeldGeometry g(SeedBranch());
  for (const auto& [s, y] : {std::pair{200.0, 14.0}, std::pair{650.0, 30.0},
                             std::pair{1200.0, 38.0}}) {
    const WeldFrame f = g.Frame(s, y);
    // Off the surface along its normal (ignored) and guessed 0.5 mm away.
    const ProbePose got =
        WeldCoordinatesNear(g, f.p + 0.3 * f.normal, {s + 0.5, y - 0.4, 1});
    EXPECT_NEAR(got.s_mm, s, 1e-6);
    EXPECT_NEAR(got.y_mm, y, 1e-6);
    EXPECT_EQ(got.side, 1);
  }
}

TEST(WeldPlanScanTest, RefusesSimpleMotionAndAStrayGrid) {
  const WeldGeometry g(SeedBranch());
  WeldPlanRequest simple = Request();
  simple.motion.type = MotionType::kSimple;
  try {
    PlanWeldScan(g, simple, WeldScanSpec{});
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "motion.type");
  }
  WeldPlanRequest simplified = Request();
  simplified.method = Reparametrization::kSimplified;
  try {
    PlanWeldScan(g, simplified, WeldScanSpec{});
    FAIL();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "motion.reparametrization");
  }
}

}  // namespace
}  // namespace utcell::welds
