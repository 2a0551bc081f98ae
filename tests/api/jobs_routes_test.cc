#include <gtest/gtest.h>

#include "api/job_json.h"
#include "api_test_support.h"
#include "storage/job_repository.h"

namespace utcell::api {
namespace {

using testing::Body;

// The tests' own job mode: "count" jobs of `n` points; over 1000 points is
// refused with the estimate, as real modes refuse oversized scans.
std::map<std::string, JobMode> CountMode() {
  JobMode mode;
  mode.admit = [](Validator& v, const nlohmann::json&, const ApiContext&) {
    auto n = v.Number("/n", {.min = 1, .integer = true});
    nlohmann::json estimate = {
        {"points", n ? *n : 0}, {"ascan_bytes", 0}, {"cell_time_s", 0}};
    if (n && *n > 1000) {
      throw ApiError::Unprocessable("/n", "too many points")
          .WithMember("estimate", estimate);
    }
    return JobAdmission{.estimate = estimate};
  };
  return {{"count", mode}};
}

TEST(JobRoutes, SubmitAnswers202WithLocationAndEstimate) {
  testing::TestApi api(CountMode());
  auto r = api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":7})");
  ASSERT_EQ(r.status, 202) << r.body;
  auto body = Body(r);
  EXPECT_EQ(body["state"], "queued");
  EXPECT_EQ(body["estimate"]["points"], 7);
  EXPECT_EQ(r.Header("Location"),
            "/api/v1/jobs/" + body["id"].get<std::string>());
  EXPECT_EQ(api.wakes, 1);
  auto got = api.Call("GET", std::string(r.Header("Location")));
  ASSERT_EQ(got.status, 200);
  EXPECT_EQ(Body(got)["progress"]["points_total"], 7);
  EXPECT_EQ(Body(got)["mode"], "count");
}

TEST(JobRoutes, ValidationFailuresAre422WithPointers) {
  testing::TestApi api(CountMode());
  auto missing = api.Call("POST", "/api/v1/jobs", R"({"mode":"count"})");
  EXPECT_EQ(missing.status, 422);
  EXPECT_EQ(Body(missing)["errors"][0]["pointer"], "/n");
  auto big = api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":5000})");
  EXPECT_EQ(big.status, 422);
  EXPECT_EQ(Body(big)["estimate"]["points"], 5000);
  auto unknown =
      api.Call("POST", "/api/v1/jobs", R"({"mode":"through_transmission"})");
  EXPECT_EQ(unknown.status, 422);
  EXPECT_EQ(Body(unknown)["errors"][0]["pointer"], "/mode");
  auto array = api.Call("POST", "/api/v1/jobs", "[1,2]");
  EXPECT_EQ(array.status, 422);
  auto text = api.Call("POST", "/api/v1/jobs", "mode=count", "text/plain");
  EXPECT_EQ(text.status, 415);
  auto broken = api.Call("POST", "/api/v1/jobs", R"({"mode":)");
  EXPECT_EQ(broken.status, 400);
  EXPECT_TRUE(Body(broken).contains("position"));
  storage::JobRepository jobs(api.db);
  EXPECT_EQ(jobs.CountQueued(), 0);  // nothing stored by refused requests
}

TEST(JobRoutes, FullQueueAnswers503WithRetryAfter) {
  testing::TestApi api(CountMode());
  api.context.limits.max_queued_jobs = 2;
  EXPECT_EQ(
      api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":1})").status,
      202);
  EXPECT_EQ(
      api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":1})").status,
      202);
  auto full = api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":1})");
  EXPECT_EQ(full.status, 503);
  EXPECT_EQ(full.Header("Retry-After"), "5");
}

TEST(JobRoutes, ListIsNewestFirstWithStateFilterAndCursor) {
  testing::TestApi api(CountMode());
  std::vector<std::string> ids;
  for (int i = 0; i < 5; ++i) {
    ids.push_back(Body(
        api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":1})"))["id"]);
  }
  auto page1 = Body(api.Call("GET", "/api/v1/jobs?limit=3"));
  ASSERT_EQ(page1["items"].size(), 3u);
  EXPECT_EQ(page1["items"][0]["id"], ids[4]);
  ASSERT_TRUE(page1["next_cursor"].is_string());
  auto page2 =
      Body(api.Call("GET", "/api/v1/jobs?limit=3&cursor=" +
                               page1["next_cursor"].get<std::string>()));
  ASSERT_EQ(page2["items"].size(), 2u);
  EXPECT_EQ(page2["items"][1]["id"], ids[0]);
  EXPECT_TRUE(page2["next_cursor"].is_null());
  EXPECT_EQ(
      Body(api.Call("GET", "/api/v1/jobs?state=completed"))["items"].size(),
      0u);
  EXPECT_EQ(api.Call("GET", "/api/v1/jobs?state=bogus").status, 422);
  EXPECT_EQ(api.Call("GET", "/api/v1/jobs?limit=0").status, 422);
  EXPECT_EQ(api.Call("GET", "/api/v1/jobs?cursor=';DROP TABLE jobs;--").status,
            422);
}

TEST(JobRoutes, CancelQueuedThenConflict) {
  testing::TestApi api(CountMode());
  std::string id =
      Body(api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":1})"))["id"];
  auto c = api.Call("POST", "/api/v1/jobs/" + id + "/cancel");
  EXPECT_EQ(c.status, 202);
  EXPECT_EQ(Body(c)["state"], "cancelled");
  EXPECT_EQ(api.Call("POST", "/api/v1/jobs/" + id + "/cancel").status, 409);
  EXPECT_EQ(api.Call("POST", "/api/v1/jobs/nope/cancel").status, 404);
}

TEST(JobRoutes, UnknownJobIs404AndDeleteNeedsATerminalJob) {
  testing::TestApi api(CountMode());
  EXPECT_EQ(api.Call("GET", "/api/v1/jobs/../../etc/passwd").status, 404);
  EXPECT_EQ(api.Call("GET", "/api/v1/jobs/1%27%20OR%201=1").status, 404);
  std::string id =
      Body(api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":1})"))["id"];
  EXPECT_EQ(api.Call("DELETE", "/api/v1/jobs/" + id).status, 409);
  api.Call("POST", "/api/v1/jobs/" + id + "/cancel");
  EXPECT_EQ(api.Call("DELETE", "/api/v1/jobs/" + id).status, 204);
  EXPECT_EQ(api.Call("GET", "/api/v1/jobs/" + id).status, 404);
}

TEST(JobRoutes, EventStreamSendsSnapshotsUntilTerminal) {
  testing::TestApi api(CountMode());
  std::string id =
      Body(api.Call("POST", "/api/v1/jobs", R"({"mode":"count","n":4})"))["id"];
  auto r = api.Call("GET", "/api/v1/jobs/" + id + "/events");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/event-stream");
  ASSERT_TRUE(r.stream);
  std::string out;
  EXPECT_EQ(r.stream->Poll(out), StreamSource::State::kData);
  EXPECT_NE(out.find("event: state"), std::string::npos);
  EXPECT_NE(out.find("\"state\":\"queued\""), std::string::npos);
  out.clear();
  EXPECT_EQ(r.stream->Poll(out), StreamSource::State::kIdle);
  storage::JobRepository jobs(api.db);
  jobs.UpdateProgress(id, 2, 4, 0.5);
  api.events.Publish(id, JobJson(*jobs.Get(id)));
  EXPECT_EQ(r.stream->Poll(out), StreamSource::State::kData);
  EXPECT_NE(out.find("event: progress"), std::string::npos);
  EXPECT_NE(out.find("\"points_done\":2"), std::string::npos);
  std::string id_line = out.substr(out.find("id: ") + 4);
  id_line = id_line.substr(0, id_line.find('\n'));
  out.clear();
  jobs.RequestCancel(id);
  api.events.Publish(id, JobJson(*jobs.Get(id)));
  EXPECT_EQ(r.stream->Poll(out), StreamSource::State::kEnd);
  EXPECT_NE(out.find("\"state\":\"cancelled\""), std::string::npos);

  // A client that reconnects with the last id it saw gets only newer events.
  Request again;
  again.method = "GET";
  again.path = "/api/v1/jobs/" + id + "/events";
  again.headers.insert_or_assign("Last-Event-ID", id_line);
  auto r2 = api.router->Dispatch(again);
  std::string out2;
  EXPECT_EQ(r2.stream->Poll(out2), StreamSource::State::kEnd);
  EXPECT_NE(out2.find("cancelled"), std::string::npos);
  // Only the one event after the client's last id: no replay of the earlier
  // ones.
  EXPECT_EQ(out2.find("data: "), out2.rfind("data: "));
}

}  // namespace
}  // namespace utcell::api
