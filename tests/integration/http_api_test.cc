// The real utcell-server on a loopback port with a temporary database: meta
// endpoints, error mapping and the HTTP front end's limits.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "server_process.h"

namespace utcell::testing {
namespace {

class HttpApi : public ::testing::Test {
 protected:
  void SetUp() override {
    server_ = std::make_unique<ServerProcess>(
        dir_.path() / "utcell.db",
        std::vector<std::string>{"--max-body-bytes", "65536",
                                 "--header-timeout-ms", "1000",
                                 "--body-timeout-ms", "1000"});
    client_ = std::make_unique<HttpClient>(server_->port());
  }
  TempDir dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<HttpClient> client_;
};

TEST_F(HttpApi, HealthzMetricsAndOpenApi) {
  auto health = client_->Get("/healthz");
  EXPECT_EQ(health.status, 200);
  EXPECT_EQ(health.Json()["status"], "ok");
  // A request is counted when its response has been written, which may be
  // just after the client has read it: a pipelined /metrics can be rendered
  // first. Asked again for at most 2 s.
  const std::string counted =
      R"(utcell_http_requests_total{method="GET",route="/healthz",status="200"} 1)";
  auto metrics = client_->Get("/metrics");
  for (int attempt = 0;
       attempt < 100 && metrics.body.find(counted) == std::string::npos;
       ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    metrics = client_->Get("/metrics");
  }
  EXPECT_EQ(metrics.status, 200);
  EXPECT_NE(metrics.body.find(counted), std::string::npos) << metrics.body;
  auto doc = client_->Get("/api/v1/openapi.json");
  ASSERT_EQ(doc.status, 200);
  auto json = doc.Json();
  EXPECT_EQ(json["openapi"], "3.1.0");
  EXPECT_TRUE(json["paths"].contains("/api/v1/jobs/{id}/events"));
}

TEST_F(HttpApi, ErrorsAreProblemJson) {
  auto nf = client_->Get("/api/v1/nothing-here");
  EXPECT_EQ(nf.status, 404);
  EXPECT_EQ(nf.Header("content-type"), "application/problem+json");
  auto m = client_->Request("PUT", "/healthz");
  EXPECT_EQ(m.status, 405);
  EXPECT_EQ(m.Header("allow"), "GET, HEAD");
  auto bad = client_->Request("POST", "/api/v1/jobs", "{\"mode\": ");
  EXPECT_EQ(bad.status, 400);
  EXPECT_EQ(bad.Json()["status"], 400);
  auto type = client_->Request("POST", "/api/v1/jobs", "mode=x", "text/plain");
  EXPECT_EQ(type.status, 415);
  auto invalid = client_->Request("POST", "/api/v1/jobs", R"({"mode": 3})");
  EXPECT_EQ(invalid.status, 422);
  EXPECT_EQ(invalid.Json()["errors"][0]["pointer"], "/mode");
  // The connection survived all of it.
  EXPECT_EQ(client_->Get("/healthz").status, 200);
}

TEST_F(HttpApi, BodyOverTheLimitIs413) {
  std::string big(70000, 'x');
  auto r = client_->Request("POST", "/api/v1/jobs", big);
  EXPECT_EQ(r.status, 413);
  // Decided from Content-Length, before any body byte is sent.
  std::string raw = client_->Raw(
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\n"
      "Content-Length: 100000000\r\n\r\n");
  EXPECT_NE(raw.find("HTTP/1.1 413"), std::string::npos) << raw;
  EXPECT_EQ(HttpClient(server_->port()).Get("/healthz").status, 200);
}

TEST_F(HttpApi, HugeHeaderIs431AndGarbageIs400) {
  std::string raw = client_->Raw("GET /healthz HTTP/1.1\r\nHost: x\r\nX-Big: " +
                                 std::string(40000, 'a') + "\r\n\r\n");
  EXPECT_NE(raw.find("HTTP/1.1 431"), std::string::npos) << raw.substr(0, 200);
  std::string garbage = client_->Raw("\x16\x03\x01 not http at all\r\n\r\n");
  EXPECT_NE(garbage.find("HTTP/1.1 400"), std::string::npos) << garbage;
  EXPECT_EQ(client_->Get("/healthz").status, 200);
}

TEST_F(HttpApi, SlowHeaderIsTimedOut) {
  // Half a request line, then silence: the server closes the connection after
  // its 1 s header timeout instead of holding it (our own deadline is 10 s).
  auto start = std::chrono::steady_clock::now();
  std::string raw = client_->Raw("GET /heal", std::chrono::seconds(10));
  auto elapsed = std::chrono::steady_clock::now() - start;
  EXPECT_EQ(raw, "");
  EXPECT_LT(elapsed, std::chrono::seconds(9));
  EXPECT_EQ(HttpClient(server_->port()).Get("/healthz").status, 200);
}

TEST_F(HttpApi, SlowBodyIsTimedOut) {
  auto start = std::chrono::steady_clock::now();
  std::string raw = client_->Raw(
      "POST /api/v1/jobs HTTP/1.1\r\nHost: x\r\nContent-Type: "
      "application/json\r\n"
      "Content-Length: 1000\r\n\r\n{\"mode\":",
      std::chrono::seconds(10));
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::seconds(9));
  EXPECT_EQ(raw.find("HTTP/1.1 2"), std::string::npos);
}

TEST_F(HttpApi, PipelinedRequestsAreAnsweredInOrder) {
  std::string one = "GET /healthz HTTP/1.1\r\nHost: x\r\n\r\n";
  std::string last =
      "GET /nope HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n";
  std::string raw = client_->Raw(one + one + one + last);
  size_t first = raw.find("HTTP/1.1 200");
  size_t second = raw.find("HTTP/1.1 200", first + 1);
  size_t third = raw.find("HTTP/1.1 200", second + 1);
  size_t fourth = raw.find("HTTP/1.1 404");
  ASSERT_NE(third, std::string::npos) << raw;
  EXPECT_LT(third, fourth);
}

TEST_F(HttpApi, HeadHasNoBody) {
  std::string raw = client_->Raw(
      "HEAD /healthz HTTP/1.1\r\nHost: x\r\nConnection: close\r\n\r\n");
  EXPECT_NE(raw.find("Content-Length: 15"), std::string::npos) << raw;
  EXPECT_EQ(raw.find("{\"status\""), std::string::npos);
}

TEST_F(HttpApi, SigtermExitsCleanly) {
  EXPECT_EQ(client_->Get("/healthz").status, 200);
  int status = server_->Terminate();
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 0);
}

TEST(HttpApiStartup, RefusesNonLoopbackWithoutToken) {
  TempDir dir;
  EXPECT_THROW(ServerProcess(dir.path() / "x.db", {"--bind", "0.0.0.0"}),
               std::runtime_error);
}

TEST(HttpApiAuth, TokensGuardWrites) {
  TempDir dir;
  ServerProcess server(dir.path() / "x.db",
                       {"--token", "correct-horse-battery", "--diagnostics"});
  HttpClient client(server.port());
  EXPECT_EQ(client.Get("/healthz").status, 200);
  auto no = client.Request("POST", "/api/v1/jobs", R"({"mode":"diagnostic"})");
  EXPECT_EQ(no.status, 401);
  EXPECT_EQ(no.Header("www-authenticate"), "Bearer realm=\"utcell\"");
  auto wrong = client.Request(
      "POST", "/api/v1/jobs", R"({"mode":"diagnostic"})", "application/json",
      {{"Authorization", "Bearer correct-horse-batterz"}});
  EXPECT_EQ(wrong.status, 401);
  auto ok = client.Request("POST", "/api/v1/jobs",
                           R"({"mode":"diagnostic","diagnostic":{"steps":1}})",
                           "application/json",
                           {{"Authorization", "Bearer correct-horse-battery"}});
  EXPECT_EQ(ok.status, 202) << ok.body;
  EXPECT_EQ(server.Log().find("correct-horse"), std::string::npos);
}

}  // namespace
}  // namespace utcell::testing
