#include "api/pose_json.h"

#include "engine/geometry/euler.h"

namespace utcell::api {

namespace {
nlohmann::json Euler(const Eigen::Matrix3d& R) {
  geometry::EulerXyz e = geometry::EulerXyzFromRotation(R);
  return {Degrees(e.alpha_rad), Degrees(e.beta_rad), Degrees(e.gamma_rad)};
}
}  // namespace

nlohmann::json PoseJson(const Eigen::Isometry3d& X) {
  const Eigen::Vector3d p = X.translation();
  return {{"position_mm", {p.x(), p.y(), p.z()}},
          {"euler_xyz_deg", Euler(X.linear())}};
}

nlohmann::json MatrixJson(const Eigen::Matrix3d& R) {
  nlohmann::json rows = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) rows.push_back({R(i, 0), R(i, 1), R(i, 2)});
  return rows;
}

nlohmann::json TransformJson(const Eigen::Isometry3d& X) {
  nlohmann::json rows = nlohmann::json::array();
  const Eigen::Matrix4d m = X.matrix();
  for (int i = 0; i < 4; ++i)
    rows.push_back({m(i, 0), m(i, 1), m(i, 2), m(i, 3)});
  const Eigen::Vector3d p = X.translation();
  return {{"matrix", rows},
          {"translation_mm", {p.x(), p.y(), p.z()}},
          {"euler_xyz_deg", Euler(X.linear())}};
}

}  // namespace utcell::api
