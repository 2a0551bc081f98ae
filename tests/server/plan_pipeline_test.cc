#include "server/plan_pipeline.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace utcell::server
