#include "api/artifact_response.h"

#include <gtest/gtest.h>

#include "api_test_support.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"

namespace utcell::api {
namespace {

class ArtifactResponseTest : public ::testing::Test {
 protected:
  storage::JobRecord AddJob(storage::JobState state) {
    storage::JobRepository jobs(api_.db);
    storage::JobRecord job = jobs.Insert({.mode = "plan"});
    if (state != storage::JobState::kQueued) jobs.SetState(job.id, state);
    return *jobs.Get(job.id);
  }

  testing::TestApi api_;
};

TEST_F(ArtifactResponseTest, ServesTheBytesWithEtagAndCacheControl) {
  auto job = AddJob(storage::JobState::kCompleted);
  storage::ArtifactRepository artifacts(api_.db);
  std::string etag =
      artifacts.Put(job.id, "report.json", "application/json", R"({"a":1})");
  Request request;
  Response r = ArtifactResponse(api_.context, request, job.id, "report.json");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "application/json");
  EXPECT_EQ(r.body, R"({"a":1})");
  EXPECT_EQ(r.Header("ETag"), etag);
  EXPECT_EQ(r.Header("Cache-Control"), "private, max-age=3600");
}

TEST_F(ArtifactResponseTest, MatchingIfNoneMatchIs304WithoutBody) {
  auto job = AddJob(storage::JobState::kCompleted);
  storage::ArtifactRepository artifacts(api_.db);
  std::string etag =
      artifacts.Put(job.id, "joints.png", "image/png", std::string_view("png"));
  Request request;
  request.headers.insert_or_assign("If-None-Match", etag);
  Response r = ArtifactResponse(api_.context, request, job.id, "joints.png");
  EXPECT_EQ(r.status, 304);
  EXPECT_TRUE(r.body.empty());
  EXPECT_EQ(r.content_type, "image/png");
  EXPECT_EQ(r.Header("ETag"), etag);
}

TEST_F(ArtifactResponseTest, MissingArtifactIs404NamingIt) {
  auto job = AddJob(storage::JobState::kCompleted);
  Request request;
  try {
    ArtifactResponse(api_.context, request, job.id, "report.json");
    FAIL() << "no 404";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 404);
    EXPECT_EQ(e.detail(), "job '" + job.id + "' has no report.json");
  }
}

TEST_F(ArtifactResponseTest, RequireFinishedJobReturnsATerminalJob) {
  auto job = AddJob(storage::JobState::kFailed);
  EXPECT_EQ(RequireFinishedJob(api_.context, job.id, "its A-scans").id, job.id);
}

TEST_F(ArtifactResponseTest, RequireFinishedJobIs409WhileRunning) {
  auto job = AddJob(storage::JobState::kScanning);
  try {
    RequireFinishedJob(api_.context, job.id, "its A-scans");
    FAIL() << "no 409";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 409);
    EXPECT_EQ(e.detail(), "job '" + job.id +
                              "' is scanning; its A-scans are served once it "
                              "has finished");
  }
}

TEST_F(ArtifactResponseTest, RequireFinishedJobIs404ForAnUnknownJob) {
  try {
    RequireFinishedJob(api_.context, "nope", "its C-scan");
    FAIL() << "no 404";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 404);
    EXPECT_EQ(e.detail(), "no job with id 'nope'");
  }
}

}  // namespace
}  // namespace utcell::api
