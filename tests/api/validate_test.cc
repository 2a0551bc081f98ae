#include "api/validate.h"

#include <gtest/gtest.h>

namespace utcell::api {
namespace {

Request JsonRequest(std::string body, std::string type = "application/json") {
  Request r;
  r.method = "POST";
  r.headers.insert_or_assign("Content-Type", type);
  r.body = std::move(body);
  return r;
}

TEST(ParseJsonBody, AcceptsJsonAndPlusJson) {
  EXPECT_EQ(ParseJsonBody(JsonRequest(R"({"a":1})"))["a"], 1);
  EXPECT_EQ(
      ParseJsonBody(JsonRequest(R"([1])", "application/merge-patch+json"))[0],
      1);
}

TEST(ParseJsonBody, WrongMediaTypeIs415) {
  try {
    ParseJsonBody(JsonRequest("{}", "text/plain"));
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 415);
  }
}

TEST(ParseJsonBody, MalformedIs400WithPosition) {
  for (std::string bad : {"{", "{\"a\":NaN}", "{\"a\":1,}", "", "\xff\xfe"}) {
    try {
      ParseJsonBody(JsonRequest(bad));
      FAIL() << bad;
    } catch (const ApiError& e) {
      EXPECT_EQ(e.status(), 400) << bad;
    }
  }
}

TEST(ParseJsonBody, InvalidUtf8InStringIs400) {
  try {
    ParseJsonBody(JsonRequest("{\"name\":\"\xc3\x28\"}"));
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_TRUE(e.members().contains("position"));
  }
}

TEST(Validator, CollectsEveryErrorWithItsPointer) {
  auto root = nlohmann::json::parse(
      R"({"scan":{"step_pitch_mm":-1,"speed_mm_per_s":"fast","pattern":"spiral"}})");
  Validator v(root);
  v.Number("/scan/step_pitch_mm", {.exclusive_min = 0});
  v.Number("/scan/speed_mm_per_s", {.exclusive_min = 0});
  v.Enum("/scan/pattern", {"zigzag", "oneway"});
  v.Number("/scan/sampling_pitch_mm");
  ASSERT_EQ(v.errors().size(), 4u);
  EXPECT_EQ(v.errors()[0].pointer, "/scan/step_pitch_mm");
  EXPECT_NE(v.errors()[0].message.find("greater than 0"), std::string::npos);
  EXPECT_EQ(v.errors()[1].pointer, "/scan/speed_mm_per_s");
  EXPECT_NE(v.errors()[1].message.find("string"), std::string::npos);
  EXPECT_EQ(v.errors()[2].pointer, "/scan/pattern");
  EXPECT_EQ(v.errors()[3].message, "is required");
  try {
    v.ThrowIfErrors();
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(e.errors().size(), 4u);
  }
}

TEST(Validator, NumbersRespectBoundsAndIntegers) {
  auto root =
      nlohmann::json::parse(R"({"a":1e308,"b":2.5,"c":10,"d":[1,2,"x"]})");
  Validator v(root);
  EXPECT_FALSE(v.Number("/a", {.max = 1e6}));
  EXPECT_FALSE(v.Number("/b", {.integer = true}));
  EXPECT_EQ(*v.Number("/c", {.min = 0, .max = 10, .integer = true}), 10);
  EXPECT_FALSE(v.Vector("/d", 3));
  EXPECT_EQ(v.errors().back().pointer, "/d/2");
  EXPECT_FALSE(v.Number("/missing", {}, false));
  EXPECT_EQ(v.errors().size(), 3u);
}

TEST(Validator, ArraysAreBounded) {
  auto root = nlohmann::json{{"p", nlohmann::json::array({1, 2, 3, 4})}};
  Validator v(root);
  EXPECT_EQ(v.Array("/p", true, 3), nullptr);
  EXPECT_NE(v.errors()[0].message.find("at most 3"), std::string::npos);
}

TEST(Validator, RejectsUnknownMembers) {
  auto root = nlohmann::json::parse(R"({"scan":{"step_pitch_mm":1,"stpe":2}})");
  Validator v(root);
  v.RejectUnknown("/scan", {"step_pitch_mm"});
  ASSERT_EQ(v.errors().size(), 1u);
  EXPECT_EQ(v.errors()[0].pointer, "/scan/stpe");
}

TEST(Validator, PointerEscapesAndArrayIndices) {
  auto root = nlohmann::json::parse(R"({"a/b":{"~k":[5,6]}})");
  Validator v(root);
  EXPECT_EQ(*v.Number("/a~1b/~0k/1"), 6);
  EXPECT_FALSE(v.Number("/a~1b/~0k/9"));
}

TEST(QueryNumber, ParsesAndRejects) {
  Request r;
  r.query = {{"u_mm", "12.5"}, {"bad", "12x"}, {"inf", "inf"}, {"neg", "-3"}};
  EXPECT_EQ(*QueryNumber(r, "u_mm"), 12.5);
  EXPECT_FALSE(QueryNumber(r, "absent"));
  EXPECT_THROW(QueryNumber(r, "bad"), ApiError);
  EXPECT_THROW(QueryNumber(r, "inf"), ApiError);
  EXPECT_THROW(QueryNumber(r, "neg", {.min = 0}), ApiError);
}

}  // namespace
}  // namespace utcell::api

namespace utcell::api {
namespace {

// Found by the hostile-input suite: nlohmann reports an overflowing number
// literal as out_of_range (not parse_error), which used to reach the 500 path.
TEST(ParseJsonBody, NumberOverflowIs400NotA500) {
  Request r;
  r.method = "POST";
  r.headers.insert_or_assign("Content-Type", "application/json");
  r.body = R"({"mode": "plan", "scan": {"step_pitch_mm": 1e400}})";
  try {
    ParseJsonBody(r);
    FAIL() << "expected a 400";
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 400);
    EXPECT_NE(e.detail().find("1e400"), std::string::npos) << e.detail();
  }
  r.body = R"({"shape": {"length_mm": -1e999}})";
  EXPECT_THROW(ParseJsonBody(r), ApiError);
}

}  // namespace
}  // namespace utcell::api
