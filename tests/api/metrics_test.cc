#include "api/metrics.h"

#include <gtest/gtest.h>

namespace utcell::api {
namespace {

TEST(Metrics, CountsRequestsAndHistogramsByRoute) {
  Metrics m;
  m.ObserveRequest("GET", "/healthz", 200, std::chrono::microseconds(120));
  m.ObserveRequest("GET", "/healthz", 200, std::chrono::milliseconds(3));
  m.ObserveRequest("POST", "/api/v1/jobs", 422, std::chrono::milliseconds(1));
  std::string text = m.Serialize();
  EXPECT_NE(text.find("# TYPE utcell_http_requests_total counter"),
            std::string::npos);
  EXPECT_NE(
      text.find(
          R"(utcell_http_requests_total{method="GET",route="/healthz",status="200"} 2)"),
      std::string::npos)
      << text;
  EXPECT_NE(
      text.find(
          R"(utcell_http_request_duration_seconds_count{route="/healthz"} 2)"),
      std::string::npos);
  EXPECT_NE(text.find(R"(status="422")"), std::string::npos);
}

TEST(Metrics, GaugesAndJobCounters) {
  Metrics m;
  m.SetQueueDepth(3, 1);
  m.JobFinished("plan", "completed");
  m.ConnectionOpened();
  std::string text = m.Serialize();
  EXPECT_NE(text.find("utcell_jobs_queued 3"), std::string::npos) << text;
  EXPECT_NE(text.find("utcell_jobs_running 1"), std::string::npos);
  EXPECT_NE(
      text.find(
          R"(utcell_jobs_finished_total{mode="plan",state="completed"} 1)"),
      std::string::npos);
  EXPECT_NE(text.find("utcell_http_connections 1"), std::string::npos);
}

}  // namespace
}  // namespace utcell::api
