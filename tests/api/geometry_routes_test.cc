#include "api/geometry_routes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <random>

#include "api_test_support.h"

namespace utcell::api {
namespace {

using testing::Body;

TEST(PostprocessRoute, JsonZigzagKeepsXAlongTheFirstLine) {
  testing::TestApi api;
  // Two lines of a zig-zag on a plane z = 0, normal +z; the second runs back.
  nlohmann::json points = nlohmann::json::array();
  for (int i = 0; i < 5; ++i) points.push_back({i * 1.0, 0, 0, 0, 0, 1});
  for (int i = 4; i >= 0; --i) points.push_back({i * 1.0, 1, 0, 0, 0, 2});
  auto r = api.Call("POST", "/api/v1/trajectories/postprocess",
                    nlohmann::json{{"points", points}}.dump());
  ASSERT_EQ(r.status, 200) << r.body;
  auto body = Body(r);
  ASSERT_EQ(body["points"].size(), 10u);
  for (const auto& p : body["points"]) {
    // X column of the rotation is +x everywhere; Z is the (normalised) normal.
    EXPECT_NEAR(p["rotation"][0][0].get<double>(), 1.0, 1e-12);
    EXPECT_NEAR(p["rotation"][2][2].get<double>(), 1.0, 1e-12);
    EXPECT_NEAR(p["euler_xyz_deg"][2].get<double>(), 0.0, 1e-9);
  }
  EXPECT_EQ(body["summary"]["count"], 10);

  auto off = api.Call(
      "POST", "/api/v1/trajectories/postprocess",
      nlohmann::json{{"points", points}, {"x_axis_constraint", false}}.dump());
  auto flipped = Body(off)["points"][7];
  EXPECT_NEAR(flipped["rotation"][0][0].get<double>(), -1.0,
              1e-12);  // X follows motion
}

TEST(PostprocessRoute, CsvBodyWithHeaderAndLineNumbersInErrors) {
  testing::TestApi api;
  auto ok = api.Call("POST", "/api/v1/trajectories/postprocess",
                     "x;y;z;tx;ty;tz\n0;0;0;0;0;1\n1;0;0;0;0;1\n", "text/csv");
  ASSERT_EQ(ok.status, 200) << ok.body;
  EXPECT_EQ(Body(ok)["points"].size(), 2u);
  auto bad = api.Call("POST", "/api/v1/trajectories/postprocess",
                      "0,0,0,0,0,1\n1,0,0,0,0,0\n", "text/csv");
  EXPECT_EQ(bad.status, 422);
  EXPECT_NE(Body(bad)["detail"].get<std::string>().find("line 2"),
            std::string::npos)
      << bad.body;
}

TEST(PostprocessRoute, InvalidJsonPointsArePointedAt) {
  testing::TestApi api;
  auto r = api.Call("POST", "/api/v1/trajectories/postprocess",
                    R"({"points": [[0,0,0,0,0,1], [1,0,0,0,"x",1], [1,2,3]]})");
  ASSERT_EQ(r.status, 422);
  auto errors = Body(r)["errors"];
  ASSERT_EQ(errors.size(), 2u);
  EXPECT_EQ(errors[0]["pointer"], "/points/1/4");
  EXPECT_EQ(errors[1]["pointer"], "/points/2");
  auto zero = api.Call("POST", "/api/v1/trajectories/postprocess",
                       R"({"points": [[0,0,0,0,0,1], [1,0,0,0,0,0]]})");
  EXPECT_EQ(zero.status, 422);
  EXPECT_EQ(Body(zero)["errors"][0]["pointer"], "/points/1");
  EXPECT_EQ(
      api.Call("POST", "/api/v1/trajectories/postprocess", R"({"points": []})")
          .status,
      422);
  EXPECT_EQ(
      api.Call("POST", "/api/v1/trajectories/postprocess", R"({"pts": []})")
          .status,
      422);
}

TEST(PostprocessRoute, PointCountIsLimited) {
  testing::TestApi api;
  api.context.limits.max_trajectory_points = 3;
  auto r = api.Call(
      "POST", "/api/v1/trajectories/postprocess",
      R"({"points": [[0,0,0,0,0,1],[1,0,0,0,0,1],[2,0,0,0,0,1],[3,0,0,0,0,1]]})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Body(r)["errors"][0]["pointer"], "/points");
}

Eigen::Isometry3d Known() {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(1, 2, 3).normalized())
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(2400, -150, 80);
  return X;
}

TEST(CalibrationRoute, RecoversAKnownTransform) {
  testing::TestApi api;
  Eigen::Isometry3d X_SM = Known();
  nlohmann::json m = nlohmann::json::array(), s = nlohmann::json::array();
  std::vector<Eigen::Vector3d> pts = {{400, 0, 0},
                                      {0, 400, 0},
                                      {0, 0, 400},
                                      {-400, -300, 200},
                                      {300, -200, -350}};
  for (const auto& p : pts) {
    Eigen::Vector3d q = X_SM * p;
    m.push_back({p.x(), p.y(), p.z()});
    s.push_back({q.x(), q.y(), q.z()});
  }
  auto r = api.Call(
      "POST", "/api/v1/calibrations/robots",
      nlohmann::json{{"master_points_mm", m}, {"slave_points_mm", s}}.dump());
  ASSERT_EQ(r.status, 200) << r.body;
  auto b = Body(r);
  EXPECT_EQ(b["method"], "least_squares");
  EXPECT_LT(b["rms_mm"].get<double>(), 1e-9);
  EXPECT_EQ(b["residuals_mm"].size(), 5u);
  EXPECT_NEAR(b["X_SM"]["translation_mm"][0].get<double>(), 2400, 1e-9);
  EXPECT_NEAR(b["X_SM"]["matrix"][3][3].get<double>(), 1.0, 0);
}

TEST(CalibrationRoute, RefusesMismatchedCollinearAndMalformedSets) {
  testing::TestApi api;
  auto mismatch = api.Call(
      "POST", "/api/v1/calibrations/robots",
      R"({"master_points_mm": [[0,0,0],[100,0,0],[0,100,0]], "slave_points_mm": [[0,0,0],[100,0,0]]})");
  EXPECT_EQ(mismatch.status, 422);
  EXPECT_EQ(Body(mismatch)["errors"][0]["pointer"], "/slave_points_mm");
  auto collinear = api.Call(
      "POST", "/api/v1/calibrations/robots",
      R"({"master_points_mm": [[0,0,0],[100,0,0],[200,0,0.01]], "slave_points_mm": [[0,0,0],[100,0,0],[200,0,0]]})");
  EXPECT_EQ(collinear.status, 422);
  EXPECT_NE(Body(collinear)["detail"].get<std::string>().find("collinear"),
            std::string::npos)
      << collinear.body;
  auto wrong =
      api.Call("POST", "/api/v1/calibrations/robots",
               R"({"master_points_mm": [[0,0]], "slave_points_mm": "x"})");
  EXPECT_EQ(wrong.status, 422);
  EXPECT_EQ(Body(wrong)["errors"].size(), 2u);
}

TEST(WorkpieceRoute, FrameFromThreePointsAndTheOtherRobot) {
  testing::TestApi api;
  Eigen::Isometry3d X_SM = Known();
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 4; ++i) {
    rows.push_back({X_SM.matrix()(i, 0), X_SM.matrix()(i, 1),
                    X_SM.matrix()(i, 2), X_SM.matrix()(i, 3)});
  }
  auto r = api.Call("POST", "/api/v1/calibrations/workpiece",
                    nlohmann::json{{"origin_mm", {1000, 200, 0}},
                                   {"x_point_mm", {1500, 200, 0}},
                                   {"xy_point_mm", {1200, 600, 0}},
                                   {"X_SM", {{"matrix", rows}}}}
                        .dump());
  ASSERT_EQ(r.status, 200) << r.body;
  auto b = Body(r);
  EXPECT_NEAR(b["X_MW"]["translation_mm"][0].get<double>(), 1000, 1e-9);
  EXPECT_NEAR(b["X_MW"]["matrix"][0][0].get<double>(), 1, 1e-12);  // x along +x
  Eigen::Vector3d o_S = X_SM * Eigen::Vector3d(1000, 200, 0);
  EXPECT_NEAR(b["X_SW"]["translation_mm"][1].get<double>(), o_S.y(), 1e-9);
  auto collinear = api.Call(
      "POST", "/api/v1/calibrations/workpiece",
      R"({"origin_mm":[0,0,0],"x_point_mm":[100,0,0],"xy_point_mm":[200,0,0]})");
  EXPECT_EQ(collinear.status, 422);
  auto not_rigid = api.Call(
      "POST", "/api/v1/calibrations/workpiece",
      R"({"origin_mm":[0,0,0],"x_point_mm":[100,0,0],"xy_point_mm":[0,100,0],"X_SM":{"matrix":[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]}})");
  EXPECT_EQ(not_rigid.status, 422);
  EXPECT_EQ(Body(not_rigid)["errors"][0]["pointer"], "/X_SM/matrix");
}

}  // namespace
}  // namespace utcell::api
