#include "server/jobs/diagnostic_pipeline.h"

#include <gtest/gtest.h>

#include "storage/artifact_repository.h"
#include "storage/migrations.h"

namespace utcell::jobs {
namespace {

TEST(DiagnosticJobMode, ValidatesOnlyWhenEnabled) {
  api::ApiContext context;
  auto mode = DiagnosticJobMode();
  nlohmann::json request = {{"mode", "diagnostic"},
                            {"diagnostic", {{"steps", 5}}}};
  api::Validator off(request);
  mode.admit(off, request, context);
  EXPECT_FALSE(off.ok());
  context.diagnostics = true;
  api::Validator on(request);
  auto estimate = mode.admit(on, request, context).estimate;
  EXPECT_TRUE(on.ok());
  EXPECT_EQ(estimate["points"], 5);
  nlohmann::json bad = {
      {"mode", "diagnostic"},
      {"diagnostic", {{"steps", 0}, {"step_ms", -1}, {"x", 1}}}};
  api::Validator v(bad);
  mode.admit(v, bad, context);
  EXPECT_EQ(v.errors().size(), 3u);
}

TEST(DiagnosticPipeline, RunsEveryStepOnceAndResumesFromItsCheckpoint) {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  storage::JobRepository jobs(db);
  nlohmann::json request = {{"mode", "diagnostic"},
                            {"diagnostic", {{"steps", 6}}}};
  auto job =
      jobs.Insert({.mode = "diagnostic", .request_json = request.dump()});
  // First attempt stops after three steps (as at a shutdown).
  int checks = 0;
  DiagnosticPipeline pipeline;
  {
    JobContext context(
        job, request, db, [&] { return ++checks > 3; },
        [](const storage::JobRecord&) {});
    EXPECT_THROW(pipeline.Run(context), Stopped);
  }
  auto stopped = *jobs.Get(job.id);
  ASSERT_TRUE(stopped.checkpoint_json);
  JobContext resumed(
      stopped, request, db, [] { return false; },
      [](const storage::JobRecord&) {});
  pipeline.Run(resumed);
  storage::ArtifactRepository artifacts(db);
  auto result = artifacts.Get(job.id, "diagnostic");
  ASSERT_TRUE(result);
  std::string text(reinterpret_cast<const char*>(result->data.data()),
                   result->data.size());
  EXPECT_EQ(nlohmann::json::parse(text)["steps"],
            nlohmann::json({0, 1, 2, 3, 4, 5}));
}

TEST(DiagnosticPipeline, FailAtStepIsAStageError) {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  storage::JobRepository jobs(db);
  nlohmann::json request = {
      {"mode", "diagnostic"},
      {"diagnostic", {{"steps", 4}, {"fail_at_step", 2}}}};
  auto job =
      jobs.Insert({.mode = "diagnostic", .request_json = request.dump()});
  JobContext context(
      job, request, db, [] { return false; }, [](const storage::JobRecord&) {});
  DiagnosticPipeline pipeline;
  try {
    pipeline.Run(context);
    FAIL();
  } catch (const StageError& e) {
    EXPECT_EQ(e.stage(), "scanning");
  }
}

}  // namespace
}  // namespace utcell::jobs
