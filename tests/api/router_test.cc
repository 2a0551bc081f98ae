#include "api/router.h"

#include <gtest/gtest.h>

#include "api/problem.h"

namespace utcell::api {
namespace {

Router MakeRouter() {
  Router router;
  RouteDoc doc{.summary = "s", .responses = {{200, "ok"}}};
  router.Add("GET", "/api/v1/jobs", doc, [](Request&) {
    return Response::Json(200, {{"route", "list"}});
  });
  router.Add("GET", "/api/v1/jobs/{id}", doc, [](Request& r) {
    return Response::Json(200,
                          {{"route", "get"}, {"id", r.path_params.at("id")}});
  });
  router.Add("POST", "/api/v1/jobs/{id}/cancel", doc, [](Request&) {
    return Response::Json(202, {{"route", "cancel"}});
  });
  router.Add("GET", "/api/v1/jobs/special", doc, [](Request&) {
    return Response::Json(200, {{"route", "literal"}});
  });
  router.Add("GET", "/boom", doc,
             [](Request&) -> Response { throw std::runtime_error("bug"); });
  router.Add("GET", "/bad", doc, [](Request&) -> Response {
    throw ApiError::Unprocessable("/x", "must be positive");
  });
  return router;
}

Request Make(std::string method, std::string path) {
  Request r;
  r.method = std::move(method);
  r.path = std::move(path);
  return r;
}

TEST(Router, MatchesLiteralsAndParameters) {
  Router router = MakeRouter();
  Request r = Make("GET", "/api/v1/jobs/abc123");
  Response res = router.Dispatch(r);
  EXPECT_EQ(res.status, 200);
  EXPECT_EQ(nlohmann::json::parse(res.body)["id"], "abc123");
  Request list = Make("GET", "/api/v1/jobs");
  EXPECT_EQ(nlohmann::json::parse(router.Dispatch(list).body)["route"], "list");
}

TEST(Router, LiteralSegmentWinsOverParameter) {
  Router router = MakeRouter();
  Request r = Make("GET", "/api/v1/jobs/special");
  EXPECT_EQ(nlohmann::json::parse(router.Dispatch(r).body)["route"], "literal");
}

TEST(Router, UnknownPathIs404ProblemJson) {
  Router router = MakeRouter();
  Request r = Make("GET", "/nope");
  std::string label;
  Response res = router.Dispatch(r, &label);
  EXPECT_EQ(res.status, 404);
  EXPECT_EQ(res.content_type, "application/problem+json");
  EXPECT_EQ(label, "unmatched");
  auto body = nlohmann::json::parse(res.body);
  EXPECT_EQ(body["status"], 404);
  EXPECT_EQ(body["title"], "Not Found");
}

TEST(Router, WrongMethodIs405WithAllow) {
  Router router = MakeRouter();
  Request r = Make("DELETE", "/api/v1/jobs/x/cancel");
  Response res = router.Dispatch(r);
  EXPECT_EQ(res.status, 405);
  EXPECT_EQ(res.Header("Allow"), "POST");
  Request g = Make("PUT", "/api/v1/jobs");
  EXPECT_EQ(router.Dispatch(g).Header("Allow"), "GET, HEAD");
}

TEST(Router, HeadIsServedByGet) {
  Router router = MakeRouter();
  Request r = Make("HEAD", "/api/v1/jobs");
  EXPECT_EQ(router.Dispatch(r).status, 200);
}

TEST(Router, HandlerExceptionsBecomeProblems) {
  Router router = MakeRouter();
  Request boom = Make("GET", "/boom");
  std::string label;
  EXPECT_EQ(router.Dispatch(boom, &label).status, 500);
  EXPECT_EQ(label, "/boom");
  Request bad = Make("GET", "/bad");
  Response res = router.Dispatch(bad);
  EXPECT_EQ(res.status, 422);
  EXPECT_EQ(nlohmann::json::parse(res.body)["errors"][0]["pointer"], "/x");
}

TEST(Router, EmptySegmentsDoNotMatchParameters) {
  Router router = MakeRouter();
  Request r = Make("GET", "/api/v1/jobs//cancel");
  EXPECT_EQ(router.Dispatch(r).status, 404);
}

// A GET takes exactly the query parameters its RouteDoc lists; the router
// refuses the others, naming each, before the handler runs. Other methods
// check their own (an STL upload's parameters depend on the media type).
TEST(Router, GetRefusesQueryParametersItsDocDoesNotList) {
  Router router;
  int calls = 0;
  RouteDoc doc{.summary = "s",
               .query = {{"limit", "integer", "page size"}},
               .responses = {{200, "ok"}}};
  router.Add("GET", "/list", doc, [&calls](Request&) {
    ++calls;
    return Response::Json(200, {});
  });
  router.Add("POST", "/list", doc, [&calls](Request&) {
    ++calls;
    return Response::Json(201, {});
  });
  router.Add("GET", "/plain", {.summary = "s", .responses = {{200, "ok"}}},
             [&calls](Request&) {
               ++calls;
               return Response::Json(200, {});
             });
  Request known = Make("GET", "/list");
  known.query = {{"limit", "3"}};
  EXPECT_EQ(router.Dispatch(known).status, 200);
  Request unknown = Make("GET", "/list");
  unknown.query = {{"limit", "3"}, {"limt", "3"}, {"a/b~", "1"}};
  Response r = router.Dispatch(unknown);
  EXPECT_EQ(r.status, 422);
  auto body = nlohmann::json::parse(r.body);
  ASSERT_EQ(body["errors"].size(), 2u) << r.body;
  EXPECT_EQ(body["errors"][0]["pointer"], "/query/a~1b~0");
  EXPECT_EQ(body["errors"][1]["pointer"], "/query/limt");
  EXPECT_NE(body["errors"][1]["message"].get<std::string>().find("(limit)"),
            std::string::npos);
  Request head = Make("HEAD", "/plain");
  head.query = {{"x", "1"}};
  r = router.Dispatch(head);
  EXPECT_EQ(r.status, 422);
  EXPECT_NE(r.body.find("it takes none"), std::string::npos) << r.body;
  Request post = Make("POST", "/list");
  post.query = {{"other", "1"}};
  EXPECT_EQ(router.Dispatch(post).status, 201);
  EXPECT_EQ(calls, 2);
}

TEST(SplitPath, KeepsEmptySegments) {
  EXPECT_EQ(SplitPath("/a//b/"), (std::vector<std::string>{"a", "", "b", ""}));
  EXPECT_EQ(SplitPath("/a/b"), (std::vector<std::string>{"a", "b"}));
  EXPECT_TRUE(SplitPath("/").empty());
}

TEST(Router, TrailingSlashIsAnotherPath) {
  Router router = MakeRouter();
  Request r = Make("GET", "/api/v1/jobs/");
  EXPECT_EQ(router.Dispatch(r).status, 404);
}

}  // namespace
}  // namespace utcell::api
