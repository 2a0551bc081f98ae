#include <gtest/gtest.h>

#include "api_test_support.h"

namespace utcell::api {
namespace {

TEST(MetaRoutes, HealthzAnswersOkAfterQueryingTheDatabase) {
  testing::TestApi api;
  auto r = api.Call("GET", "/healthz");
  EXPECT_EQ(r.status, 200);
  EXPECT_EQ(testing::Body(r), (nlohmann::json{{"status", "ok"}}));
}

TEST(MetaRoutes, MetricsIsPrometheusText) {
  testing::TestApi api;
  api.metrics.ObserveRequest("GET", "/healthz", 200,
                             std::chrono::milliseconds(1));
  auto r = api.Call("GET", "/metrics");
  EXPECT_EQ(r.status, 200);
  EXPECT_TRUE(r.content_type.starts_with("text/plain; version=0.0.4"));
  EXPECT_NE(r.body.find("utcell_http_requests_total"), std::string::npos);
}

}  // namespace
}  // namespace utcell::api
