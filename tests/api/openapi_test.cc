#include "api/openapi.h"

#include <gtest/gtest.h>

#include "api_test_support.h"

namespace utcell::api {
namespace {

TEST(OpenApi, EveryRouteOfTheServerIsDocumented) {
  testing::TestApi api;
  auto problems = UndocumentedRoutes(*api.router);
  EXPECT_TRUE(problems.empty()) << ::testing::PrintToString(problems);
  nlohmann::json doc = BuildOpenApi(*api.router);
  EXPECT_EQ(doc["openapi"], "3.1.0");
  for (const Route& route : api.router->routes()) {
    std::string method = route.method;
    for (char& c : method) c = static_cast<char>(std::tolower(c));
    EXPECT_TRUE(doc["paths"].contains(route.pattern)) << route.pattern;
    EXPECT_TRUE(doc["paths"][route.pattern].contains(method))
        << route.method << " " << route.pattern;
  }
}

TEST(OpenApi, DetectsAnUndocumentedRoute) {
  Router router;
  router.Add("POST", "/x", {}, [](Request&) { return Response{}; });
  auto problems = UndocumentedRoutes(router);
  ASSERT_EQ(problems.size(), 3u);  // summary, success response, request body
  EXPECT_NE(problems[0].find("POST /x"), std::string::npos);
}

TEST(OpenApi, PathParametersAndProblemComponent) {
  Router router;
  router.Add("GET", "/jobs/{id}", {.summary = "s", .responses = {{200, "ok"}}},
             [](Request&) { return Response{}; });
  auto doc = BuildOpenApi(router);
  auto params = doc["paths"]["/jobs/{id}"]["get"]["parameters"];
  ASSERT_EQ(params.size(), 1u);
  EXPECT_EQ(params[0]["name"], "id");
  EXPECT_EQ(params[0]["in"], "path");
  EXPECT_TRUE(doc["components"]["schemas"].contains("Problem"));
}

TEST(OpenApi, ServedDocumentIsTheRouterDocument) {
  testing::TestApi api;
  auto r = api.Call("GET", "/api/v1/openapi.json");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(testing::Body(r), BuildOpenApi(*api.router));
}

}  // namespace
}  // namespace utcell::api
