#include "api/pose_json.h"

#include <gtest/gtest.h>

namespace utcell::api {
namespace {

TEST(PoseJson, EulerXyzInDegreesAndPosition) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX()) *
                Eigen::AngleAxisd(0.2, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(1, 2, 3);
  auto j = PoseJson(X);
  EXPECT_EQ(j["position_mm"], nlohmann::json({1.0, 2.0, 3.0}));
  EXPECT_NEAR(j["euler_xyz_deg"][0].get<double>(), Degrees(0.1), 1e-10);
  EXPECT_NEAR(j["euler_xyz_deg"][1].get<double>(), Degrees(0.2), 1e-10);
  EXPECT_NEAR(j["euler_xyz_deg"][2].get<double>(), Degrees(0.3), 1e-10);
  auto t = TransformJson(X);
  EXPECT_EQ(t["matrix"].size(), 4u);
  EXPECT_EQ(t["matrix"][3], nlohmann::json({0.0, 0.0, 0.0, 1.0}));
  EXPECT_NEAR(t["matrix"][0][3].get<double>(), 1.0, 0);
}

}  // namespace
}  // namespace utcell::api
