#pragma once

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace utcell::api {

/// A pose P of shared/API.md: {"position_mm": [x, y, z], "euler_xyz_deg": [α,
/// β, γ]} with X-Y-Z Euler angles as in seed 000 Eq. 15 (R =
/// Rx(α)·Ry(β)·Rz(γ)).
nlohmann::json PoseJson(const Eigen::Isometry3d& X);

/// The pose as {"matrix": 4×4 rows, "translation_mm", "euler_xyz_deg"}.
nlohmann::json TransformJson(const Eigen::Isometry3d& X);

/// Rows of a 3×3 matrix.
nlohmann::json MatrixJson(const Eigen::Matrix3d& R);

/// Radians → degrees.
inline double Degrees(double rad) { return rad * 57.29577951308232; }

}  // namespace utcell::api
