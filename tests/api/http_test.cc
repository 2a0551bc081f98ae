#include "api/http.h"

#include <gtest/gtest.h>

namespace utcell::api {
namespace {

TEST(PercentDecode, DecodesEscapesAndPlus) {
  EXPECT_EQ(*PercentDecode("a%20b%2Fc", false), "a b/c");
  EXPECT_EQ(*PercentDecode("a+b", true), "a b");
  EXPECT_EQ(*PercentDecode("a+b", false), "a+b");
}

TEST(PercentDecode, RejectsMalformedEscapes) {
  EXPECT_FALSE(PercentDecode("%", false));
  EXPECT_FALSE(PercentDecode("%2", false));
  EXPECT_FALSE(PercentDecode("%zz", false));
  EXPECT_FALSE(PercentDecode("abc%4", false));
}

TEST(ParseTarget, SplitsPathAndQuery) {
  std::string path;
  std::map<std::string, std::string> query;
  ASSERT_TRUE(
      ParseTarget("/api/v1/jobs?state=queued&limit=5&x=a%26b", path, query));
  EXPECT_EQ(path, "/api/v1/jobs");
  EXPECT_EQ(query.at("state"), "queued");
  EXPECT_EQ(query.at("limit"), "5");
  EXPECT_EQ(query.at("x"), "a&b");
}

TEST(ParseTarget, RejectsNonOriginFormAndBadEscapes) {
  std::string path;
  std::map<std::string, std::string> query;
  EXPECT_FALSE(ParseTarget("", path, query));
  EXPECT_FALSE(ParseTarget("http://x/y", path, query));
  EXPECT_FALSE(ParseTarget("/a%zz", path, query));
  EXPECT_FALSE(ParseTarget("/a?b=%", path, query));
}

TEST(Request, HeadersAreCaseInsensitiveAndMediaTypeDropsParameters) {
  Request r;
  r.headers.insert_or_assign("Content-Type", "Application/JSON; charset=utf-8");
  EXPECT_EQ(r.Header("content-type"), "Application/JSON; charset=utf-8");
  EXPECT_EQ(r.MediaType(), "application/json");
  EXPECT_EQ(r.Header("missing"), "");
}

TEST(Response, JsonAndHeaders) {
  Response r = Response::Json(201, {{"a", 1}});
  r.With("Location", "/x");
  EXPECT_EQ(r.status, 201);
  EXPECT_EQ(r.body, R"({"a":1})");
  EXPECT_EQ(r.Header("location"), "/x");
}

}  // namespace
}  // namespace utcell::api
