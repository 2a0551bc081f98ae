#include "server/jobs/weld_execution.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/errors.h"

namespace utcell::jobs {
namespace {

welds::WeldPart SeedBranch() {
  welds::WeldPart part;
  part.shape = welds::SeedExampleBranchWeld();
  part.wall_mm = 15.0;
  part.material = *welds::FindWallMaterial("steel");
  part.bead.cap_width_mm = 24.0;
  return part;
}

welds::WeldPlanRequest Request() {
  welds::WeldPlanRequest r;
  r.range = welds::WeldRange{0.30, 0.40, false};
  r.motion.type = welds::MotionType::kMeander;
  r.motion.sweep_spacing_mm = 2.0;
  r.motion.sweep_offset_mm = 14.0;
  r.motion.sweep_length_mm = 24.0;
  r.motion.resolution_mm = 1.0;
  r.manipulator = welds::DefaultRrprModel();
  return r;
}

TEST(WeldExecutionTest, RecordsAreTheTriggeredPosesNearTheirGridPoints) {
  const welds::WeldGeometry g(SeedBranch());
  const welds::PlannedWeldScan p =
      welds::PlanWeldScan(g, Request(), welds::WeldScanSpec{});
  const ExecutedWeldScan e = ExecuteWeldScan(g, p, Request(), 5000.0);
  ASSERT_EQ(e.poses.size(), p.joints.size());
  EXPECT_EQ(e.cycle_s, 0.004);
  EXPECT_EQ(e.missed_triggers, 0);
  EXPECT_LT(e.max_trigger_error_mm, 0.01);
  const int ny = 25;
  for (std::size_t r = 0; r < e.poses.size(); ++r) {
    const int i = static_cast<int>(r) / ny;
    const int j = static_cast<int>(r) % ny;
    EXPECT_NEAR(e.poses[r].s_mm, p.spec.s_begin_mm + i * p.spec.s_step_mm,
                0.01);
    EXPECT_NEAR(e.poses[r].y_mm, p.spec.y_near_mm + j * p.spec.y_step_mm, 0.01);
    const kinematics::RrprJoints dq = (e.joints[r] - p.joints[r]).cwiseAbs();
    EXPECT_LT(dq[0], 1e-5);  // rad
    EXPECT_LT(dq[1], 1e-4);
    EXPECT_LT(dq[2], 0.01);  // mm
    EXPECT_LT(dq[3], 1e-4);
    EXPECT_GE(e.singularity_mm[r], Request().singularity_margin_mm);
    // The last point is reached at the law's end, its crossing found between
    // the cycles around it.
    EXPECT_LE(e.time_s[r], e.duration_s + e.cycle_s);
  }
  // Along an even sweep outwards, an odd one back: later records, later.
  EXPECT_GT(e.time_s[1], e.time_s[0]);
  EXPECT_LT(e.time_s[ny + 1], e.time_s[ny]);
  EXPECT_GT(e.time_s[ny + ny - 1], e.time_s[ny - 1]);
}

TEST(WeldExecutionTest, MissedTriggersFailTheScanByName) {
  const welds::WeldGeometry g(SeedBranch());
  const welds::PlannedWeldScan p =
      welds::PlanWeldScan(g, Request(), welds::WeldScanSpec{});
  // Triggers 1 mm apart at 1 mm/s or more come sooner than 1/PRF = 1 s.
  try {
    ExecuteWeldScan(g, p, Request(), 1.0);
    FAIL() << "accepted";
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "motion.speed_mm_per_s");
    EXPECT_NE(std::string(e.what()).find("triggers missed"), std::string::npos);
  }
}

}  // namespace
}  // namespace utcell::jobs
