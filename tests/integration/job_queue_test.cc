// The job queue end to end, on the real server: submission, listing, cancel,
// the SSE stream, persistence across a restart, and recovery after kill -9.
#include <gtest/gtest.h>

#include "database_checks.h"
#include "server_process.h"

namespace utcell::testing {
namespace {

nlohmann::json Diagnostic(int steps, int step_ms) {
  return {{"mode", "diagnostic"},
          {"diagnostic", {{"steps", steps}, {"step_ms", step_ms}}}};
}

TEST(JobQueue, SubmitRunListAndResult) {
  TempDir dir;
  ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
  HttpClient client(server.port());
  auto r = client.Post("/api/v1/jobs", Diagnostic(5, 5));
  ASSERT_EQ(r.status, 202) << r.body;
  std::string id = r.Json()["id"];
  EXPECT_EQ(r.Header("location"), "/api/v1/jobs/" + id);
  auto job = WaitForJob(client, id, IsTerminal);
  EXPECT_EQ(job["state"], "completed") << job.dump();
  EXPECT_EQ(job["progress"]["points_done"], 5);
  EXPECT_EQ(job["progress"]["fraction"], 1.0);
  EXPECT_FALSE(job["started_at"].is_null());
  EXPECT_FALSE(job["finished_at"].is_null());
  auto result = client.Get("/api/v1/jobs/" + id + "/artifacts/diagnostic");
  ASSERT_EQ(result.status, 200);
  EXPECT_EQ(result.Json()["steps"], nlohmann::json({0, 1, 2, 3, 4}));
  // Conditional GET of an artifact.
  auto again =
      client.Request("GET", "/api/v1/jobs/" + id + "/artifacts/diagnostic", "",
                     "", {{"If-None-Match", result.Header("etag")}});
  EXPECT_EQ(again.status, 304);
  auto list = client.Get("/api/v1/jobs?state=completed").Json();
  ASSERT_EQ(list["items"].size(), 1u);
  EXPECT_EQ(list["items"][0]["id"], id);
  EXPECT_EQ(
      client.Post("/api/v1/jobs/" + id + "/cancel", nlohmann::json()).status,
      409);
}

TEST(JobQueue, DiagnosticModeNeedsTheFlag) {
  TempDir dir;
  ServerProcess server(dir.path() / "q.db");
  HttpClient client(server.port());
  auto r = client.Post("/api/v1/jobs", Diagnostic(1, 0));
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(r.Json()["errors"][0]["pointer"], "/mode");
}

TEST(JobQueue, CancelStopsARunningJobAtACheckpoint) {
  TempDir dir;
  ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
  HttpClient client(server.port());
  std::string id =
      client.Post("/api/v1/jobs", Diagnostic(10000, 2)).Json()["id"];
  WaitForJob(client, id, [](const nlohmann::json& j) {
    return j["progress"]["points_done"].get<int>() > 5;
  });
  auto c = client.Post("/api/v1/jobs/" + id + "/cancel", nlohmann::json());
  EXPECT_EQ(c.status, 202);
  auto job = WaitForJob(client, id, IsTerminal);
  EXPECT_EQ(job["state"], "cancelled");
  EXPECT_LT(job["progress"]["points_done"].get<int>(), 10000);
}

TEST(JobQueue, FullQueueAnswers503) {
  TempDir dir;
  ServerProcess server(dir.path() / "q.db",
                       {"--diagnostics", "--max-queued-jobs", "2"});
  HttpClient client(server.port());
  // One runs (long), two wait, the next is refused.
  std::string running =
      client.Post("/api/v1/jobs", Diagnostic(100000, 1)).Json()["id"];
  WaitForJob(client, running,
             [](const nlohmann::json& j) { return j["state"] != "queued"; });
  EXPECT_EQ(client.Post("/api/v1/jobs", Diagnostic(1, 0)).status, 202);
  EXPECT_EQ(client.Post("/api/v1/jobs", Diagnostic(1, 0)).status, 202);
  auto full = client.Post("/api/v1/jobs", Diagnostic(1, 0));
  EXPECT_EQ(full.status, 503);
  EXPECT_FALSE(full.Header("retry-after").empty());
  client.Post("/api/v1/jobs/" + running + "/cancel", nlohmann::json());
}

TEST(JobQueue, EventStreamCarriesProgressToTheEnd) {
  TempDir dir;
  ServerProcess server(dir.path() / "q.db",
                       {"--diagnostics", "--sse-heartbeat-ms", "200"});
  HttpClient client(server.port());
  std::string id = client.Post("/api/v1/jobs", Diagnostic(20, 40)).Json()["id"];
  std::string raw = client.Raw(
      "GET /api/v1/jobs/" + id + "/events HTTP/1.1\r\nHost: x\r\n\r\n",
      std::chrono::seconds(30));
  EXPECT_NE(raw.find("Content-Type: text/event-stream"), std::string::npos)
      << raw;
  EXPECT_NE(raw.find("Transfer-Encoding: chunked"), std::string::npos);
  EXPECT_NE(raw.find("event: state"), std::string::npos);
  EXPECT_NE(raw.find("event: progress"), std::string::npos);
  EXPECT_NE(raw.find("\"state\":\"completed\""), std::string::npos);
  // The stream ended by itself with the terminating chunk.
  EXPECT_NE(raw.rfind("0\r\n\r\n"), std::string::npos);
}

TEST(JobQueue, JobsSurviveARestart) {
  TempDir dir;
  std::string id;
  {
    ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
    HttpClient client(server.port());
    id = client.Post("/api/v1/jobs", Diagnostic(3, 0)).Json()["id"];
    EXPECT_EQ(WaitForJob(client, id, IsTerminal)["state"], "completed");
    EXPECT_EQ(server.Terminate(), 0);
  }
  ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
  HttpClient client(server.port());
  auto job = client.Get("/api/v1/jobs/" + id);
  ASSERT_EQ(job.status, 200);
  EXPECT_EQ(job.Json()["state"], "completed");
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/artifacts/diagnostic").status,
            200);
}

TEST(JobQueue, KillDashNineDuringAJobThenRestartResumesIt) {
  TempDir dir;
  const int steps = 400;
  std::string id;
  {
    ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
    HttpClient client(server.port());
    id = client.Post("/api/v1/jobs", Diagnostic(steps, 3)).Json()["id"];
    WaitForJob(client, id, [](const nlohmann::json& j) {
      return j["progress"]["points_done"].get<int>() >= 50;
    });
    server.Kill();  // SIGKILL: no chance to checkpoint or close anything
  }
  EXPECT_EQ(Integrity(dir.path() / "q.db"), "ok");
  ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
  HttpClient client(server.port());
  auto job = WaitForJob(client, id, IsTerminal);
  ASSERT_EQ(job["state"], "completed") << job.dump() << server.Log();
  auto steps_run = client.Get("/api/v1/jobs/" + id + "/artifacts/diagnostic")
                       .Json()["steps"];
  ASSERT_EQ(steps_run.size(),
            static_cast<size_t>(steps));  // none lost, none twice
  for (int i = 0; i < steps; ++i) EXPECT_EQ(steps_run[i], i);
  EXPECT_NE(server.Log().find("1 resumed"), std::string::npos) << server.Log();
}

TEST(JobQueue, GracefulStopLeavesAResumableJobToFinishLater) {
  TempDir dir;
  std::string id;
  {
    ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
    HttpClient client(server.port());
    id = client.Post("/api/v1/jobs", Diagnostic(300, 3)).Json()["id"];
    WaitForJob(client, id, [](const nlohmann::json& j) {
      return j["progress"]["points_done"].get<int>() >= 10;
    });
    int status = server.Terminate();
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << status;
  }
  ServerProcess server(dir.path() / "q.db", {"--diagnostics"});
  HttpClient client(server.port());
  auto job = WaitForJob(client, id, IsTerminal);
  EXPECT_EQ(job["state"], "completed") << job.dump();
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/artifacts/diagnostic")
                .Json()["steps"]
                .size(),
            300u);
}

}  // namespace
}  // namespace utcell::testing
