#include "api/result_routes.h"

#include <gtest/gtest.h>

#include <set>

#include "api_test_support.h"
#include "engine/imaging/plot.h"
#include "engine/imaging/png.h"
#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"
#include "storage/trajectory_file.h"

namespace utcell::api {
namespace {

using testing::Body;

// The size of joints.png with `robots` panels: RenderLinePanels of that many
// plots of the route's size.
cv::Size RenderedPanels(int robots) {
  std::vector<imaging::LinePlot> panels(robots);
  for (auto& p : panels) {
    p.height_px = 400;
    p.curves.push_back({"J1", {0, 1}, {0, 1}});
  }
  return imaging::RenderLinePanels(panels).size();
}

class ResultRoutes : public ::testing::Test {
 protected:
  // A plan job; with `robots` a master arm's joints, with `slave` a slave's
  // too.
  std::string Job(bool finished, bool robots, bool slave = false) {
    storage::JobRepository jobs(api_.db);
    auto job = jobs.Insert({.mode = "plan", .request_json = "{}"});
    if (finished) {
      storage::StoredTrajectory t;
      t.surface = "top";
      for (int i = 0; i < 4; ++i) {
        t.line.push_back(i / 2);
        t.u_mm.push_back(i);
        t.v_mm.push_back(0);
        Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
        X.translation() = Eigen::Vector3d(i, 0, 0);
        t.X_W_point.push_back(X);
      }
      if (robots) {
        storage::StoredTrajectory::Robot r;
        r.role = "master";
        r.model = "RX160";
        r.X_W_base.translation() = Eigen::Vector3d(1000, 0, 0);
        r.X_flange_tool.translation() = Eigen::Vector3d(0, 0, 100);
        for (int i = 0; i < 4; ++i)
          r.joints_rad.push_back({0.1 * i, 0.2, 0.3, 0.4, 0.5, 0.6});
        t.robots.push_back(r);
        if (slave) {
          r.role = "slave";
          for (auto& q : r.joints_rad) q[0] = -q[0];
          t.robots.push_back(r);
        }
      }
      storage::ArtifactRepository artifacts(api_.db);
      artifacts.Put(job.id, "trajectory.bin", "application/octet-stream",
                    storage::EncodeTrajectory(t));
      artifacts.Put(job.id, "report.json", "application/json",
                    R"({"feasible":true})");
      jobs.ClaimNext();
      jobs.SetState(job.id, storage::JobState::kCompleted);
    }
    return job.id;
  }
  testing::TestApi api_;
};

TEST_F(ResultRoutes, TrajectoryJsonHasThePosesAndJoints) {
  std::string id = Job(true, true);
  auto r = api_.Call("GET", "/api/v1/jobs/" + id + "/trajectory");
  ASSERT_EQ(r.status, 200) << r.body;
  auto b = Body(r);
  EXPECT_EQ(b["robot"], "master");
  EXPECT_EQ(b["model"], "RX160");
  ASSERT_EQ(b["points"].size(), 4u);
  auto p = b["points"][2];
  EXPECT_EQ(p["index"], 2);
  EXPECT_EQ(p["line"], 1);
  EXPECT_EQ(p["X_W_point"]["position_mm"][0], 2.0);
  EXPECT_NEAR(p["joints_deg"][0].get<double>(), 0.2 * 57.29577951308232, 1e-6);
  // The flange pose is the arm's forward kinematics of those joints.
  kinematics::Joints q;
  q << 0.2, 0.2, 0.3, 0.4, 0.5, 0.6;
  auto X = kinematics::ForwardKinematics(kinematics::Rx160(), q);
  EXPECT_NEAR(p["X_base_flange"]["position_mm"][2].get<double>(),
              X.translation().z(), 1e-6);
  Eigen::Vector3d tool_W =
      Eigen::Vector3d(1000, 0, 0) + (X * Eigen::Vector3d(0, 0, 100));
  EXPECT_NEAR(p["X_W_tool"]["position_mm"][0].get<double>(), tool_W.x(), 1e-6);
  auto page = Body(
      api_.Call("GET", "/api/v1/jobs/" + id + "/trajectory?offset=1&limit=2"));
  ASSERT_EQ(page["points"].size(), 2u);
  EXPECT_EQ(page["points"][0]["index"], 1);
}

TEST_F(ResultRoutes, TrajectoryCsvHasAHeaderAndOneRowPerPoint) {
  std::string id = Job(true, true);
  auto r = api_.Call("GET", "/api/v1/jobs/" + id + "/trajectory?format=csv");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.content_type, "text/csv");
  EXPECT_EQ(std::count(r.body.begin(), r.body.end(), '\n'), 5);
  EXPECT_TRUE(r.body.starts_with("index,line,u_mm,v_mm,point_x_mm"));
  EXPECT_NE(r.body.find("j6_deg"), std::string::npos);
}

TEST_F(ResultRoutes, UnfinishedIs409UnknownIs404BadQueryIs422) {
  std::string running = Job(false, false);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/" + running + "/trajectory").status,
            409);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/" + running + "/report").status,
            409);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/nope/trajectory").status, 404);
  std::string done = Job(true, false);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/" + done + "/trajectory?robot=third")
                .status,
            422);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/" + done + "/trajectory?format=xml")
                .status,
            422);
  EXPECT_EQ(
      api_.Call("GET", "/api/v1/jobs/" + done + "/trajectory?limit=0").status,
      422);
  EXPECT_EQ(api_.Call("GET", "/api/v1/jobs/" + done + "/joints.png").status,
            404);
  EXPECT_EQ(
      Body(api_.Call("GET", "/api/v1/jobs/" + done + "/report"))["feasible"],
      true);
}

TEST_F(ResultRoutes, JointsPngIsRenderedOnceAndCached) {
  std::string id = Job(true, true);
  auto r = api_.Call("GET", "/api/v1/jobs/" + id + "/joints.png");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "image/png");
  std::vector<uchar> bytes(r.body.begin(), r.body.end());
  cv::Mat image = imaging::DecodePng(bytes);
  EXPECT_GT(image.cols, 200);
  // One panel: the master's alone.
  EXPECT_EQ(image.size(), RenderedPanels(1));
  std::string etag(r.Header("ETag"));
  Request again;
  again.method = "GET";
  again.path = "/api/v1/jobs/" + id + "/joints.png";
  again.headers.insert_or_assign("If-None-Match", etag);
  EXPECT_EQ(api_.router->Dispatch(again).status, 304);
}

// One panel per robot, each with its six joints in six colours.
TEST_F(ResultRoutes, JointsPngHasOnePanelPerRobot) {
  std::string id = Job(true, true, /*slave=*/true);
  auto r = api_.Call("GET", "/api/v1/jobs/" + id + "/joints.png");
  ASSERT_EQ(r.status, 200) << r.body;
  std::vector<uchar> bytes(r.body.begin(), r.body.end());
  const cv::Mat image = imaging::DecodePng(bytes);
  ASSERT_EQ(image.size(), RenderedPanels(2));
  const int panel_h = image.rows / 2;
  for (int panel = 0; panel < 2; ++panel) {
    std::set<std::size_t> colours;
    const cv::Mat half =
        image(cv::Rect(0, panel * panel_h, image.cols, panel_h));
    for (std::size_t j = 0; j < 6; ++j) {
      const cv::Scalar c = imaging::CurveColor(j);
      const cv::Vec3b want(static_cast<uchar>(c[0]), static_cast<uchar>(c[1]),
                           static_cast<uchar>(c[2]));
      for (int y = 0; y < half.rows && !colours.contains(j); ++y) {
        for (int x = 0; x < half.cols; ++x) {
          if (half.at<cv::Vec3b>(y, x) == want) {
            colours.insert(j);
            break;
          }
        }
      }
    }
    EXPECT_EQ(colours.size(), 6u) << "panel " << panel;
  }
}

}  // namespace
}  // namespace utcell::api
