#include "api/cscan_routes.h"

#include <gtest/gtest.h>

#include <cmath>

#include "api/cscan_json.h"
#include "api/part_json.h"
#include "engine/imaging/png.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"
#include "storage/part_repository.h"
#include "tests/api/api_test_support.h"

namespace utcell::api {
namespace {

using testing::Body;
using testing::TestApi;

/// A completed scan job on the x+ wall of a box with stored grids, as the
/// imaging stage leaves it.
class CscanRoutesTest : public ::testing::Test {
 protected:
  CscanRoutesTest() : jobs_(api_.db), artifacts_(api_.db) {
    auto decoded = DecodePart(nlohmann::json::parse(R"({
      "name": "box", "material": "pmma",
      "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
                "height_mm": 400, "thickness_mm": 12}})"));
    storage::PartRepository parts(api_.db);
    part_id_ = parts.Insert(ToNewPart(decoded)).id;
    job_ = jobs_.Insert({.mode = "through_transmission",
                         .request_json = R"({"scan": {"surface": "x+"}})",
                         .part_id = part_id_});
    imaging::Cscan amp;
    amp.grid = {.u0_mm = 100,
                .v0_mm = 50,
                .pitch_u_mm = 0.5,
                .pitch_v_mm = 0.5,
                .width = 40,
                .height = 20};
    amp.values.assign(800, 0.0);
    for (int r = 8; r < 12; ++r)
      for (int c = 18; c < 22; ++c) amp.values[r * 40 + c] = -8.0;
    amp.values[0] = std::nan("");
    imaging::Cscan tof = amp;
    tof.quantity = imaging::Quantity::kTimeOfFlightUs;
    for (double& v : tof.values) v = 91.2;
    artifacts_.Put(job_.id, "cscan.json", "application/json",
                   CscanJson(amp).dump());
    artifacts_.Put(job_.id, "cscan_tof.json", "application/json",
                   CscanJson(tof).dump());
    artifacts_.Put(job_.id, "indications.json", "application/json",
                   R"({"reference_db": 0, "items": []})");
  }

  void Finish() {
    ASSERT_TRUE(jobs_.ClaimNext());
    jobs_.SetState(job_.id, storage::JobState::kCompleted);
  }

  Response Get(const std::string& tail, const std::string& if_none_match = "") {
    Request r;
    r.method = "GET";
    r.target = "/api/v1/jobs/" + job_.id + tail;
    ParseTarget(r.target, r.path, r.query);
    if (!if_none_match.empty())
      r.headers.insert_or_assign("If-None-Match", if_none_match);
    return api_.router->Dispatch(r);
  }

  TestApi api_;
  storage::JobRepository jobs_;
  storage::ArtifactRepository artifacts_;
  std::string part_id_;
  storage::JobRecord job_;
};

TEST_F(CscanRoutesTest, ARunningJobAnswers409) {
  for (const char* tail : {"/cscan.png", "/cscan.json", "/cscan.csv",
                           "/cscan3d.ply", "/cscan3d.glb", "/indications"})
    EXPECT_EQ(Get(tail).status, 409) << tail;
}

TEST_F(CscanRoutesTest, ThePngIsRenderedOnceAndThenServedWithItsEtag) {
  Finish();
  const Response first = Get("/cscan.png");
  ASSERT_EQ(first.status, 200) << first.body;
  EXPECT_EQ(first.content_type, "image/png");
  const std::vector<uchar> bytes(first.body.begin(), first.body.end());
  const cv::Mat image = imaging::DecodePng(bytes);
  ASSERT_FALSE(image.empty());
  EXPECT_GT(image.cols, 400);
  ASSERT_TRUE(artifacts_.Stat(job_.id, "cscan.png"));
  const std::string etag(first.Header("ETag"));
  EXPECT_FALSE(etag.empty());
  EXPECT_NE(first.Header("Cache-Control"), "");
  EXPECT_EQ(Get("/cscan.png", etag).status, 304);
  EXPECT_EQ(Get("/cscan.png").body, first.body);

  // Another view is a different stored artifact.
  const Response tof = Get("/cscan.png?quantity=tof&palette=viridis");
  ASSERT_EQ(tof.status, 200);
  EXPECT_NE(tof.Header("ETag"), etag);
  EXPECT_TRUE(artifacts_.Stat(
      job_.id, "cscan.png;quantity=tof;palette=viridis;db_range=20"));
  const Response range = Get("/cscan.png?db_range=40");
  EXPECT_EQ(range.status, 200);
  EXPECT_TRUE(artifacts_.Stat(
      job_.id, "cscan.png;quantity=amplitude;palette=paper;db_range=40"));
}

TEST_F(CscanRoutesTest, GridsAndMeshesOfBothQuantities) {
  Finish();
  auto amp = Body(Get("/cscan.json"));
  EXPECT_EQ(amp["quantity"], "amplitude");
  EXPECT_EQ(amp["width"], 40);
  EXPECT_TRUE(amp["values"][0][0].is_null());
  auto tof = Body(Get("/cscan.json?quantity=tof"));
  EXPECT_EQ(tof["quantity"], "tof");
  EXPECT_EQ(tof["unit"], "us");
  const Response csv = Get("/cscan.csv");
  ASSERT_EQ(csv.status, 200);
  EXPECT_EQ(csv.content_type, "text/csv");
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 22);
  const Response ply = Get("/cscan3d.ply");
  ASSERT_EQ(ply.status, 200) << ply.body;
  EXPECT_EQ(ply.body.substr(0, 4), "ply\n");
  EXPECT_NE(ply.body.find("element vertex 800"), std::string::npos);
  const Response glb = Get("/cscan3d.glb?quantity=tof");
  ASSERT_EQ(glb.status, 200) << glb.body;
  EXPECT_EQ(glb.body.substr(0, 4), "glTF");
  EXPECT_EQ(Get("/indications").status, 200);
}

TEST_F(CscanRoutesTest, MeshesOfANewViewNeedThePart) {
  Finish();
  ASSERT_EQ(Get("/cscan3d.ply").status, 200);  // stored before the delete
  storage::PartRepository parts(api_.db);
  ASSERT_EQ(parts.Delete(part_id_), storage::PartDeleteResult::kDeleted);
  EXPECT_EQ(Get("/cscan3d.ply").status, 200);
  const Response r = Get("/cscan3d.ply?palette=grey");
  EXPECT_EQ(r.status, 404) << r.body;
  EXPECT_NE(r.body.find("deleted"), std::string::npos);
}

TEST_F(CscanRoutesTest, BadViewsNameTheParameter) {
  Finish();
  for (const auto& [tail, pointer] :
       std::vector<std::pair<std::string, std::string>>{
           {"/cscan.png?quantity=phase", "/query/quantity"},
           {"/cscan.png?palette=jet", "/query/palette"},
           {"/cscan.png?db_range=0", "/query/db_range"},
           {"/cscan.png?db_range=abc", "/query/db_range"},
           {"/cscan3d.glb?db_range=-5", "/query/db_range"},
           {"/cscan.json?quantity=", "/query/quantity"}}) {
    const Response r = Get(tail);
    EXPECT_EQ(r.status, 422) << tail;
    EXPECT_EQ(Body(r)["errors"][0]["pointer"], pointer) << tail;
  }
}

TEST_F(CscanRoutesTest, AJobWithoutCscansAnswers404) {
  auto plan = jobs_.Insert({.mode = "plan", .request_json = "{}"});
  ASSERT_TRUE(jobs_.ClaimNext());
  ASSERT_TRUE(jobs_.ClaimNext());
  jobs_.SetState(plan.id, storage::JobState::kCompleted);
  for (const char* tail : {"/cscan.png", "/cscan.json", "/indications"}) {
    Request r;
    r.method = "GET";
    r.target = "/api/v1/jobs/" + plan.id + tail;
    ParseTarget(r.target, r.path, r.query);
    EXPECT_EQ(api_.router->Dispatch(r).status, 404) << tail;
  }
  Request r;
  r.method = "GET";
  r.target = "/api/v1/jobs/nope/cscan.png";
  ParseTarget(r.target, r.path, r.query);
  EXPECT_EQ(api_.router->Dispatch(r).status, 404);
}

}  // namespace
}  // namespace utcell::api
