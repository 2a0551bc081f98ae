#include "server/plan_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "api/part_json.h"
#include "api/trajectory_codec.h"
#include "storage/artifact_repository.h"
#include "storage/migrations.h"
#include "storage/part_repository.h"

namespace utcell::server {
namespace {

class PlanPipelineTest : public ::testing::Test {
 protected:
  PlanPipelineTest() {
    context_.database = [this]() -> storage::Database& { return db_; };
    auto decoded = api::DecodePart(nlohmann::json::parse(R"({
      "name": "box", "material": "pmma",
      "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
                "height_mm": 400, "thickness_mm": 12}})"));
    storage::PartRepository parts(db_);
    part_id_ = parts.Insert(api::ToNewPart(decoded)).id;
  }
  nlohmann::json Request(double step) {
    return {{"mode", "plan"},
            {"part_id", part_id_},
            {"scan",
             {{"surface", "x+"},
              {"region_mm", {{"u", {200, 300}}, {"v", {100, 300}}}},
              {"scan_axis", "u"},
              {"step_pitch_mm", step},
              {"sampling_pitch_mm", 0.75}}}};
  }
  storage::Database db_ = storage::OpenAndMigrate(":memory:");
  api::ApiContext context_;
  std::string part_id_;
};

TEST_F(PlanPipelineTest, ValidatesAndEstimates) {
  auto mode = PlanJobMode();
  auto request = Request(10);
  api::Validator v(request);
  std::string part;
  auto estimate = mode.validate(v, request, context_, &part);
  ASSERT_TRUE(v.ok()) << v.errors()[0].pointer;
  EXPECT_EQ(part, part_id_);
  EXPECT_EQ(estimate["lines"], 21);
  EXPECT_EQ(estimate["points"], 21 * 134);
  nlohmann::json bad = request;
  bad["scan"]["surface"] = "lid";
  api::Validator w(bad);
  mode.validate(w, bad, context_, &part);
  EXPECT_EQ(w.errors()[0].pointer, "/scan/surface");
  nlohmann::json missing = {
      {"mode", "plan"}, {"part_id", "0123456789abcdef"}, {"scan", {}}};
  api::Validator m(missing);
  EXPECT_THROW(mode.validate(m, missing, context_, &part),
               api::ApiError);  // 404 part
}

TEST_F(PlanPipelineTest, StoresTheTrajectoryWithPointFramesOnTheWall) {
  storage::JobRepository jobs(db_);
  auto request = Request(10);
  auto job = jobs.Insert(
      {.mode = "plan", .request_json = request.dump(), .part_id = part_id_});
  JobContext context(
      *jobs.ClaimNext(), request, db_, [] { return false; },
      [](const storage::JobRecord&) {});
  PlanPipeline().Run(context);
  storage::ArtifactRepository artifacts(db_);
  auto blob = artifacts.Get(job.id, "trajectory.bin");
  ASSERT_TRUE(blob);
  auto t = api::DecodeTrajectory(std::string_view(
      reinterpret_cast<const char*>(blob->data.data()), blob->data.size()));
  ASSERT_EQ(t.size(), 21u * 134u);
  for (size_t i = 0; i < t.size(); ++i) {
    // On the x+ wall: x = 520, outward normal +x = the frame's Z axis.
    EXPECT_NEAR(t.X_W_point[i].translation().x(), 520.0, 1e-9);
    EXPECT_NEAR(t.X_W_point[i].linear().col(2).x(), 1.0, 1e-12);
  }
  EXPECT_TRUE(artifacts.Get(job.id, "report.json"));
}

// The StoredTrajectory of a plan, built as the pipeline used to before it
// wrote the bytes straight from the plan.
api::StoredTrajectory StoredOf(const ScanPlan& plan,
                               const nlohmann::json& meta) {
  api::StoredTrajectory t;
  t.surface = plan.scan.surface;
  t.meta = meta;
  const auto& pts = plan.dual.points;
  for (const cell::PairedPoint& pp : pts) {
    t.line.push_back(pp.point.line);
    t.u_mm.push_back(pp.point.u_mm);
    t.v_mm.push_back(pp.point.v_mm);
    t.X_W_point.push_back(pp.point.X_WP);
    t.positioner_rad.push_back(pp.positioner_rad);
  }
  for (const bool master : {true, false}) {
    api::StoredTrajectory::Robot r;
    r.role = master ? "master" : "slave";
    r.model = master ? plan.cell.master.name : plan.cell.slave.name;
    r.X_flange_tool =
        master ? plan.cell.master_tool.X_F_T : plan.cell.slave_tool.X_F_T;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const kinematics::Joints& q = master ? pts[i].master.q : pts[i].slave.q;
      r.joints_rad.push_back({q[0], q[1], q[2], q[3], q[4], q[5]});
      // The pose the pairing derived, recomputed independently of
      // cell::ToolInW.
      Eigen::Isometry3d X_WTM, X_WTS;
      cell::ProbePoses(pts[i].point.X_WP, pts[i].point.thickness_mm,
                       plan.dual.master_water_path_mm,
                       plan.dual.slave_water_path_mm, plan.dual.master_roll_rad,
                       plan.dual.slave_roll_rad, &X_WTM, &X_WTS);
      r.X_W_tool.push_back(master ? X_WTM : X_WTS);
    }
    t.robots.push_back(std::move(r));
  }
  return t;
}

// trajectory.bin is written straight from the plan; its bytes are the
// codec's for the plan's StoredTrajectory, on a box wall (fixed positioner)
// and all round a tube (the positioner turns per point).
TEST_F(PlanPipelineTest, StoredTrajectoryIsTheCodecsEncoding) {
  auto decoded = api::DecodePart(nlohmann::json::parse(R"({
      "name": "tube", "material": "gfrp",
      "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
                "length_mm": 1500, "open_ends": 1}})"));
  storage::PartRepository parts(db_);
  const std::string tube_id = parts.Insert(api::ToNewPart(decoded)).id;
  nlohmann::json tube = {
      {"mode", "plan"},
      {"part_id", tube_id},
      {"scan",
       {{"surface", "outer"},
        {"region_mm", {{"u", {1400, 1450}}, {"v", {0, 785.3981633974483}}}},
        {"scan_axis", "u"},
        {"step_pitch_mm", 20},
        {"sampling_pitch_mm", 2}}}};
  storage::JobRepository jobs(db_);
  for (const nlohmann::json& request : {Request(10), tube}) {
    auto job = jobs.Insert({.mode = "plan",
                            .request_json = request.dump(),
                            .part_id = request["part_id"]});
    JobContext context(
        *jobs.ClaimNext(), request, db_, [] { return false; },
        [](const storage::JobRecord&) {});
    const ScanPlan plan = PlanRasterScan(context, /*report_progress=*/true);
    storage::ArtifactRepository artifacts(db_);
    auto blob = artifacts.Get(job.id, "trajectory.bin");
    ASSERT_TRUE(blob);
    const std::string bytes(reinterpret_cast<const char*>(blob->data.data()),
                            blob->data.size());
    const nlohmann::json meta = api::DecodeTrajectory(bytes).meta;
    EXPECT_EQ(meta["lines"], plan.raster.lines.size());
    const std::string expected = api::EncodeTrajectory(StoredOf(plan, meta));
    EXPECT_EQ(bytes.size(), expected.size());
    EXPECT_TRUE(bytes == expected) << request["scan"]["surface"];
    // Decoded in full: the positioner angles and the tool poses are where the
    // header says they are.
    const api::StoredTrajectory back = api::DecodeTrajectory(bytes);
    const api::StoredTrajectory want = StoredOf(plan, meta);
    EXPECT_EQ(back.positioner_rad, want.positioner_rad);
    ASSERT_EQ(back.robots.size(), 2u);
    for (std::size_t r = 0; r < 2; ++r) {
      EXPECT_EQ(back.robots[r].model, want.robots[r].model);
      EXPECT_EQ(back.robots[r].joints_rad, want.robots[r].joints_rad);
      ASSERT_EQ(back.robots[r].X_W_tool.size(), plan.dual.points.size());
      for (std::size_t i = 0; i < back.robots[r].X_W_tool.size(); ++i)
        ASSERT_TRUE(back.robots[r].X_W_tool[i].matrix() ==
                    want.robots[r].X_W_tool[i].matrix())
            << r << " " << i;
    }
    EXPECT_TRUE(EncodeScanTrajectory(plan, meta) == expected);
    EXPECT_EQ(ScanTrajectorySize(plan, meta), expected.size());
    // In pieces: the same bytes, each piece within its bound.
    std::string pieces;
    std::size_t count = 0, longest = 0;
    const std::size_t written = WriteScanTrajectory(
        plan, meta,
        [&](std::string_view piece) {
          pieces.append(piece);
          ++count;
          if (count > 1) longest = std::max(longest, piece.size());
        },
        4000);
    EXPECT_EQ(written, expected.size());
    EXPECT_TRUE(pieces == expected);
    EXPECT_GT(count, expected.size() / (4000 + 96));
    EXPECT_LE(longest, 4000u + 96u);
    // The raster's points are released; their trigger flags are kept: none
    // on a line's lead-in and lead-out points.
    EXPECT_EQ(plan.dual.points.size(), plan.triggers.size());
    EXPECT_TRUE(plan.raster.points.empty());
    std::size_t lead = 0;
    for (const auto& line : plan.raster.lines)
      lead += line.count - line.scan_points;
    EXPECT_EQ(static_cast<std::size_t>(std::count(plan.triggers.begin(),
                                                  plan.triggers.end(), false)),
              lead);
    const auto& mid = plan.dual.points[plan.dual.points.size() / 2].point;
    EXPECT_EQ(plan.mid_point.u_mm, mid.u_mm);
    EXPECT_EQ(plan.mid_point.v_mm, mid.v_mm);
  }
}

}  // namespace
}  // namespace utcell::server
