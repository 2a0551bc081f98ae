#include "api/route_table.h"

#include <gtest/gtest.h>

#include <string>

namespace utcell::api {
namespace {

Response Echo(ApiContext& context, Request& request) {
  return Response::Json(200, {{"id", request.path_params.at("id")},
                              {"diagnostics", context.diagnostics}});
}

Request Get(const std::string& path) {
  Request r;
  r.method = "GET";
  r.target = path;
  r.path = path;
  return r;
}

TEST(AddRoutes, AddsEveryEntryInOrderWithItsDoc) {
  ApiContext context;
  Router router;
  AddRoutes(router, context,
            {{"GET", "/a/{id}", {.summary = "first"}, Echo},
             {"DELETE", "/a/{id}", {.summary = "second"}, Echo}});
  ASSERT_EQ(router.routes().size(), 2u);
  EXPECT_EQ(router.routes()[0].method, "GET");
  EXPECT_EQ(router.routes()[0].pattern, "/a/{id}");
  EXPECT_EQ(router.routes()[0].doc.summary, "first");
  EXPECT_EQ(router.routes()[1].method, "DELETE");
  EXPECT_EQ(router.routes()[1].doc.summary, "second");
}

TEST(AddRoutes, HandlersGetTheContextAndTheRequest) {
  ApiContext context;
  context.diagnostics = true;
  Router router;
  AddRoutes(router, context, {{"GET", "/a/{id}", {.summary = "s"}, Echo}});
  Request request = Get("/a/7");
  Response r = router.Dispatch(request);
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(nlohmann::json::parse(r.body),
            nlohmann::json({{"id", "7"}, {"diagnostics", true}}));
}

}  // namespace
}  // namespace utcell::api
