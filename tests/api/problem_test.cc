#include "api/problem.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"
#include "storage/database.h"

namespace utcell::api {
namespace {

nlohmann::json Body(const Response& r) { return nlohmann::json::parse(r.body); }

TEST(Problem, HasRfc9457Members) {
  Response r =
      ProblemResponse(ApiError::Conflict("job is running"), "/api/v1/x");
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(r.content_type, "application/problem+json");
  auto b = Body(r);
  EXPECT_EQ(b["type"], "about:blank");
  EXPECT_EQ(b["title"], "Conflict");
  EXPECT_EQ(b["status"], 409);
  EXPECT_EQ(b["detail"], "job is running");
  EXPECT_EQ(b["instance"], "/api/v1/x");
}

TEST(Problem, ValidationErrorsCarryPointers) {
  auto e = ApiError::Unprocessable(
      {{"/scan/step_pitch_mm", "must be > 0"}, {"/part_id", "is required"}});
  auto b = Body(ProblemResponse(e));
  EXPECT_EQ(b["status"], 422);
  ASSERT_EQ(b["errors"].size(), 2u);
  EXPECT_EQ(b["errors"][0]["pointer"], "/scan/step_pitch_mm");
  EXPECT_NE(b["detail"].get<std::string>().find("/part_id"), std::string::npos);
}

TEST(Problem, ExtraMembersAndHeaders) {
  ApiError e(503, "Service Unavailable", "full");
  e.WithHeader("Retry-After", "5").WithMember("estimate", {{"points", 3}});
  Response r = ProblemResponse(e);
  EXPECT_EQ(r.Header("Retry-After"), "5");
  EXPECT_EQ(Body(r)["estimate"]["points"], 3);
}

TEST(FieldToPointer, ConvertsEngineFieldNames) {
  EXPECT_EQ(FieldToPointer("/scan", "step_pitch_mm"), "/scan/step_pitch_mm");
  EXPECT_EQ(FieldToPointer("", "defects[2].diameter_mm"),
            "/defects/2/diameter_mm");
  EXPECT_EQ(FieldToPointer("", "points[12]"), "/points/12");
  EXPECT_EQ(FieldToPointer("/x", ""), "/x");
  EXPECT_EQ(FieldToPointer("", "a/b~c"), "/a~1b~0c");
}

Response Map(std::exception_ptr p) { return MapException(p, "/i", "/scan"); }

TEST(MapException, EngineErrorsAre422WithPointer) {
  auto r = Map(std::make_exception_ptr(utcell::InvalidArgument(
      "step_pitch_mm", "step_pitch_mm must be > 0, got -1")));
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Body(r)["errors"][0]["pointer"], "/scan/step_pitch_mm");
  auto inf = Map(std::make_exception_ptr(utcell::Infeasible("out of reach")));
  EXPECT_EQ(inf.status, 422);
}

TEST(MapException, JsonParseErrorIs400WithPosition) {
  try {
    auto parsed = nlohmann::json::parse("{\"a\": }");
    ADD_FAILURE() << parsed.dump();
    FAIL();
  } catch (...) {
    auto r = Map(std::current_exception());
    EXPECT_EQ(r.status, 400);
    EXPECT_EQ(Body(r)["position"], 7);
  }
}

TEST(MapException, StorageFullAndBusy) {
  auto full = Map(std::make_exception_ptr(storage::Error(
      storage::ErrorKind::kFull, 13, "database or disk is full")));
  EXPECT_EQ(full.status, 507);
  auto busy = Map(std::make_exception_ptr(
      storage::Error(storage::ErrorKind::kBusy, 5, "database is locked")));
  EXPECT_EQ(busy.status, 503);
  EXPECT_EQ(busy.Header("Retry-After"), "1");
}

TEST(MapException, UnknownExceptionIs500WithoutDetailLeak) {
  auto r = Map(std::make_exception_ptr(std::runtime_error("secret internals")));
  EXPECT_EQ(r.status, 500);
  EXPECT_EQ(Body(r)["detail"], "internal error");
}

// A failed job's problem: the stage is its title and a member, the extra
// members sit beside them, and an extra that is not an object is dropped.
TEST(JobProblem, NamesTheStageBesideTheExtraMembers) {
  const nlohmann::json p =
      JobProblem("scanning", "the controller stopped",
                 {{"records_stored", 12}, {"field", "joints"}});
  EXPECT_EQ(p["type"], "about:blank");
  EXPECT_EQ(p["title"], "scanning failed");
  EXPECT_EQ(p["stage"], "scanning");
  EXPECT_EQ(p["detail"], "the controller stopped");
  EXPECT_EQ(p["records_stored"], 12);
  EXPECT_EQ(p["field"], "joints");
  const nlohmann::json q = JobProblem("queue", "no pipeline", 3);
  EXPECT_EQ(q.size(), 4u);
  // The extra members cannot replace the four the problem is made of.
  const nlohmann::json r = JobProblem("cell", "collision", {{"stage", "x"}});
  EXPECT_EQ(r["stage"], "cell");
}

}  // namespace
}  // namespace utcell::api
