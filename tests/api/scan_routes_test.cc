#include "api/scan_routes.h"

#include <gtest/gtest.h>

#include "storage/job_repository.h"
#include "storage/scan_repository.h"
#include "tests/api/api_test_support.h"

namespace utcell::api {
namespace {

using testing::Body;
using testing::TestApi;

constexpr int kSamples = 8;

class ScanRoutesTest : public ::testing::Test {
 protected:
  ScanRoutesTest() : jobs_(api_.db), scans_(api_.db) {
    job_ = jobs_.Insert({.mode = "through_transmission", .request_json = "{}"});
    scans_.Create(job_.id,
                  R"({"start_us": 80.5, "sample_rate_mhz": 50, "gain_db": 20,
                      "water_path_rx_mm": 61, "units": {"full_scale_counts": 2047}})",
                  kSamples, 30, storage::SampleCompression::kNone);
    std::vector<storage::ScanRecord> records;
    std::vector<std::int16_t> samples;
    for (int i = 0; i < 30; ++i) {
      storage::ScanRecord r;
      r.u_mm = 100 + 0.5 * (i % 10);
      r.v_mm = 50 + 0.5 * (i / 10);
      r.line = i / 10;
      r.time_s = 0.01 * i;
      r.flags = i == 7 ? 1u : 0u;  // a missed trigger
      // The slave probe 61 mm in front of the wall, looking back at it (-x).
      r.p_W_TS = {581, r.u_mm, r.v_mm};
      r.q_W_TS = {std::sqrt(0.5), 0, -std::sqrt(0.5), 0};  // Ry(-90°): z → -x
      records.push_back(r);
      for (int j = 0; j < kSamples; ++j)
        samples.push_back(static_cast<std::int16_t>(i * 10 + j));
    }
    scans_.AppendChunk(job_.id, 0, records, samples);
  }

  void Finish() {
    ASSERT_TRUE(jobs_.ClaimNext());
    jobs_.SetState(job_.id, storage::JobState::kCompleted);
  }

  TestApi api_;
  storage::JobRepository jobs_;
  storage::ScanRepository scans_;
  storage::JobRecord job_;
};

TEST_F(ScanRoutesTest, AnUnfinishedJobAnswers409) {
  auto r = api_.Call("GET", "/api/v1/jobs/" + job_.id + "/ascans/0");
  EXPECT_EQ(r.status, 409) << r.body;
  r = api_.Call("GET", "/api/v1/jobs/" + job_.id + "/ascans?u_mm=1&v_mm=2");
  EXPECT_EQ(r.status, 409) << r.body;
}

TEST_F(ScanRoutesTest, ByIndexGivesTheApiFieldsAndTheRecord) {
  Finish();
  auto r = api_.Call("GET", "/api/v1/jobs/" + job_.id + "/ascans/17");
  ASSERT_EQ(r.status, 200) << r.body;
  auto a = Body(r);
  EXPECT_EQ(a["index"], 17);
  EXPECT_DOUBLE_EQ(a["time_s"].get<double>(), 0.17);
  EXPECT_DOUBLE_EQ(a["u_mm"].get<double>(), 103.5);
  EXPECT_DOUBLE_EQ(a["v_mm"].get<double>(), 50.5);
  EXPECT_EQ(a["start_us"], 80.5);
  EXPECT_EQ(a["sample_rate_mhz"], 50);
  EXPECT_EQ(a["line"], 1);
  ASSERT_EQ(a["samples"].size(), static_cast<size_t>(kSamples));
  EXPECT_EQ(a["samples"][3], 173);
  // The beam meets the surface 61 mm along the slave probe's axis: x = 520.
  EXPECT_NEAR(a["position_mm"][0].get<double>(), 520.0, 1e-9);
  EXPECT_NEAR(a["position_mm"][1].get<double>(), 103.5, 1e-9);
  EXPECT_NEAR(a["position_mm"][2].get<double>(), 50.5, 1e-9);
  EXPECT_EQ(a["flags"].size(), 0u);
  auto missed = Body(api_.Call("GET", "/api/v1/jobs/" + job_.id + "/ascans/7"));
  EXPECT_EQ(missed["flags"][0], "missed_trigger");
}

TEST_F(ScanRoutesTest, NearestPicksTheClosestRecord) {
  Finish();
  auto r = api_.Call(
      "GET", "/api/v1/jobs/" + job_.id + "/ascans?u_mm=102.6&v_mm=51.2");
  ASSERT_EQ(r.status, 200) << r.body;
  auto a = Body(r);
  EXPECT_DOUBLE_EQ(a["u_mm"].get<double>(), 102.5);
  EXPECT_DOUBLE_EQ(a["v_mm"].get<double>(), 51.0);
  EXPECT_EQ(a["index"], 25);
}

TEST_F(ScanRoutesTest, BadQueriesNameTheParameter) {
  Finish();
  const std::string base = "/api/v1/jobs/" + job_.id + "/ascans";
  struct Case {
    std::string target;
    int status;
    std::string pointer;
  };
  for (const Case& c : std::vector<Case>{
           {base + "/30", 404, ""},
           {base + "/abc", 422, "/path/index"},
           {base + "/-3", 422, "/path/index"},
           {base + "/1e3", 422, "/path/index"},
           {base + "/99999999999999999999999", 422, "/path/index"},
           {base + "?v_mm=1", 422, "/query/u_mm"},
           {base + "?u_mm=1", 422, "/query/v_mm"},
           {base + "?u_mm=nan&v_mm=1", 422, "/query/u_mm"},
           {base + "?u_mm=1&v_mm=1e999", 422, "/query/v_mm"},
           {"/api/v1/jobs/nope/ascans/0", 404, ""},
           {"/api/v1/jobs/nope/ascans?u_mm=1&v_mm=1", 404, ""},
       }) {
    auto r = api_.Call("GET", c.target);
    EXPECT_EQ(r.status, c.status) << c.target << " " << r.body;
    EXPECT_EQ(r.content_type, "application/problem+json") << c.target;
    if (!c.pointer.empty()) {
      EXPECT_EQ(Body(r)["errors"][0]["pointer"], c.pointer) << c.target;
    }
  }
}

TEST_F(ScanRoutesTest, AJobWithoutAScanAnswers404) {
  auto plan = jobs_.Insert({.mode = "plan", .request_json = "{}"});
  ASSERT_TRUE(jobs_.ClaimNext());  // the scan job
  ASSERT_TRUE(jobs_.ClaimNext());  // the plan job
  jobs_.SetState(plan.id, storage::JobState::kCompleted);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/" + plan.id + "/ascans/0").status,
            404);
}

}  // namespace
}  // namespace utcell::api
