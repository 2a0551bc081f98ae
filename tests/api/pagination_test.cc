#include "api/pagination.h"

#include <gtest/gtest.h>

#include <string>

#include "api/problem.h"
#include "storage/ids.h"

namespace utcell::api {
namespace {

Request WithQuery(const std::string& target) {
  Request r;
  r.method = "GET";
  r.target = target;
  ParseTarget(target, r.path, r.query);
  return r;
}

std::string Pointer(const ApiError& e) {
  return e.errors().empty() ? "" : e.errors()[0].pointer;
}

TEST(ParsePageQuery, DefaultsToFiftyFromTheStart) {
  PageQuery page = ParsePageQuery(WithQuery("/api/v1/jobs"));
  EXPECT_EQ(page.limit, 50);
  EXPECT_FALSE(page.cursor);
}

TEST(ParsePageQuery, ReadsLimitAndCursor) {
  const std::string cursor = storage::EncodeCursor(9);
  PageQuery page =
      ParsePageQuery(WithQuery("/api/v1/parts?limit=1000&cursor=" + cursor));
  EXPECT_EQ(page.limit, 1000);
  EXPECT_EQ(page.cursor, cursor);
}

TEST(ParsePageQuery, RefusesALimitOutsideOneToAThousand) {
  for (const char* limit : {"0", "1001", "2.5", "x"}) {
    try {
      ParsePageQuery(WithQuery(std::string("/api/v1/jobs?limit=") + limit));
      FAIL() << limit;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 422) << limit;
      EXPECT_EQ(Pointer(e), "/query/limit") << limit;
    }
  }
}

TEST(ParsePageQuery, RefusesACursorNoListMade) {
  try {
    ParsePageQuery(WithQuery("/api/v1/jobs?cursor=nope"));
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(Pointer(e), "/query/cursor");
    EXPECT_EQ(e.errors()[0].message, "is not a cursor of this list");
  }
}

TEST(PageJson, HasItemsAndANullCursorOnTheLastPage) {
  EXPECT_EQ(PageJson({1, 2}, "abc"),
            nlohmann::json({{"items", {1, 2}}, {"next_cursor", "abc"}}));
  EXPECT_EQ(PageJson(nlohmann::json::array(), std::nullopt),
            nlohmann::json({{"items", nlohmann::json::array()},
                            {"next_cursor", nullptr}}));
}

TEST(PageSchema, RequiresItemsAndANullableCursor) {
  nlohmann::json s = PageSchema({{"type", "integer"}});
  EXPECT_EQ(s["properties"]["items"]["items"]["type"], "integer");
  EXPECT_EQ(s["required"], nlohmann::json({"items", "next_cursor"}));
}

TEST(PageQueryParams, DocumentLimitAndCursorWithExamples) {
  auto params = PageQueryParams();
  ASSERT_EQ(params.size(), 2u);
  EXPECT_EQ(params[0].name, "limit");
  EXPECT_EQ(params[0].example, 50);
  EXPECT_EQ(params[1].name, "cursor");
  EXPECT_TRUE(storage::DecodeCursor(params[1].example.get<std::string>()));
}

}  // namespace
}  // namespace utcell::api
