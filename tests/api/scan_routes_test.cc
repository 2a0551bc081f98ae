#include "api/scan_routes.h"

#include <gtest/gtest.h>

#include <cmath>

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
                      "water_path_rx_mm": 61, "units": {"full_scale_counts": 2047},
                      "step_pitch_mm": 0.5, "sampling_pitch_mm": 0.25})",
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
  EXPECT_NEAR(a["distance_mm"].get<double>(), std::hypot(0.1, 0.2), 1e-12);
}

// The records span u 100…104.5, v 50…51 mm; the pitch that bounds an answer
// is the step pitch (0.5 mm), the larger of the two.
TEST_F(ScanRoutesTest, NearestAnswersWithinOnePitchOfTheRecords) {
  Finish();
  const std::string base = "/api/v1/jobs/" + job_.id + "/ascans";
  // 0.4 mm beyond the edge: more than the sampling pitch, within the step's.
  auto r = api_.Call("GET", base + "?u_mm=104.9&v_mm=50");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(Body(r)["index"], 9);
  EXPECT_NEAR(Body(r)["distance_mm"].get<double>(), 0.4, 1e-9);
  r = api_.Call("GET", base + "?u_mm=100&v_mm=51.5");  // exactly one pitch
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(Body(r)["index"], 20);
  EXPECT_NEAR(Body(r)["distance_mm"].get<double>(), 0.5, 1e-9);
}

TEST_F(ScanRoutesTest, NearestFartherThanOnePitchIs404NamingTheQuery) {
  Finish();
  const std::string base = "/api/v1/jobs/" + job_.id + "/ascans";
  for (const std::string query :
       {"?u_mm=9999&v_mm=200", "?u_mm=105.01&v_mm=50", "?u_mm=99&v_mm=50.5"}) {
    auto r = api_.Call("GET", base + query);
    EXPECT_EQ(r.status, 404) << query << " " << r.body;
    EXPECT_EQ(r.content_type, "application/problem+json");
  }
  auto r = api_.Call("GET", base + "?u_mm=9999&v_mm=200");
  auto p = Body(r);
  EXPECT_EQ(p["u_mm"], 9999);
  EXPECT_EQ(p["v_mm"], 200);
  EXPECT_EQ(p["pitch_mm"], 0.5);
  EXPECT_EQ(p["nearest"]["index"], 29);  // the corner (104.5, 51)
  EXPECT_NEAR(p["nearest"]["distance_mm"].get<double>(),
              std::hypot(9999 - 104.5, 200 - 51.0), 1e-9);
  const std::string detail = p["detail"];
  EXPECT_NE(detail.find("(u_mm, v_mm) = (9999, 200)"), std::string::npos)
      << detail;
  EXPECT_NE(detail.find("one pitch (0.5 mm)"), std::string::npos) << detail;
}

// A scan whose settings give no pitch has nothing to judge "too far" by:
// every query is answered, with its distance.
TEST_F(ScanRoutesTest, NearestWithoutAPitchAnswersEveryQuery) {
  auto other =
      jobs_.Insert({.mode = "through_transmission", .request_json = "{}"});
  scans_.Create(other.id, "{}", kSamples, 1, storage::SampleCompression::kNone);
  storage::ScanRecord record;
  record.u_mm = 10;
  record.v_mm = 20;
  scans_.AppendChunk(other.id, 0, std::vector<storage::ScanRecord>{record},
                     std::vector<std::int16_t>(kSamples, 0));
  ASSERT_TRUE(jobs_.ClaimNext());
  ASSERT_TRUE(jobs_.ClaimNext());
  jobs_.SetState(other.id, storage::JobState::kCompleted);
  auto r =
      api_.Call("GET", "/api/v1/jobs/" + other.id + "/ascans?u_mm=13&v_mm=24");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_DOUBLE_EQ(Body(r)["distance_mm"].get<double>(), 5.0);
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
