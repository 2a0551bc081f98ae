#include "engine/geometry/calibration.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <sstream>
#include <utility>

#include "engine/core/errors.h"
#include "engine/geometry/frames.h"

namespace utcell::geometry {
namespace {

constexpr const char* kMasterField = "master_points_mm";
constexpr const char* kSlaveField = "slave_points_mm";

std::string Indexed(const char* field, std::size_t i) {
  return std::string(field) + "[" + std::to_string(i) + "]";
}

std::string Format(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << "[" << p.x() << ", " << p.y() << ", " << p.z() << "]";
  return out.str();
}

void CheckCounts(std::span<const Eigen::Vector3d> points_M,
                 std::span<const Eigen::Vector3d> points_S,
                 std::size_t min_points, std::size_t max_points,
                 const char* method_name) {
  if (points_M.size() != points_S.size()) {
    std::ostringstream message;
    message << "got " << points_M.size() << " master points and "
            << points_S.size()
            << " slave points; give one slave point per master point, the "
               "same physical points in the same order";
    throw InvalidArgument(kSlaveField, message.str());
  }
  if (points_M.size() < min_points) {
    std::ostringstream message;
    message << method_name << " needs at least " << min_points
            << " point pairs, got " << points_M.size();
    throw InvalidArgument(kMasterField, message.str());
  }
  if (points_M.size() > max_points) {
    std::ostringstream message;
    message << "got " << points_M.size() << " point pairs, at most "
            << max_points << " are accepted";
    throw InvalidArgument(kMasterField, message.str());
  }
}

// Finite values and no point measured twice.
void CheckPointSet(std::span<const Eigen::Vector3d> points, const char* field,
                   const CalibrationOptions& options) {
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite()) {
      throw InvalidArgument(Indexed(field, i),
                            "the point has a non-finite coordinate (NaN or "
                            "infinity): " +
                                Format(points[i]));
    }
  }
  for (std::size_t i = 0; i < points.size(); ++i) {
    for (std::size_t j = i + 1; j < points.size(); ++j) {
      const double distance_mm = (points[i] - points[j]).norm();
      if (distance_mm < options.min_point_separation_mm) {
        std::ostringstream message;
        message << "points " << i << " and " << j << " coincide ("
                << distance_mm << " mm apart, less than "
                << options.min_point_separation_mm
                << " mm): each pair must be a different physical point; "
                   "remove the duplicate or measure another point";
        throw InvalidArgument(Indexed(field, j), message.str());
      }
    }
  }
}

Eigen::Vector3d Centroid(std::span<const Eigen::Vector3d> points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

// RMS spreads (mm) along the principal axes of the set, largest first.
Eigen::Vector3d PrincipalSpreads(std::span<const Eigen::Vector3d> points) {
  const Eigen::Vector3d c = Centroid(points);
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& p : points) {
    scatter += (p - c) * (p - c).transpose();
  }
  scatter /= static_cast<double>(points.size());
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(scatter);
  return svd.singularValues().cwiseMax(0.0).cwiseSqrt();
}

// Refuses a set whose spread off its best-fit line (dimension 1) or plane
// (dimension 2) is too small. Returns the relative thickness.
double CheckThickness(std::span<const Eigen::Vector3d> points,
                      const char* field, int dimension,
                      const CalibrationOptions& options) {
  const Eigen::Vector3d spread = PrincipalSpreads(points);
  const double thickness_mm =
      dimension == 1 ? std::hypot(spread(1), spread(2)) : spread(2);
  const double relative = spread(0) > 0.0 ? thickness_mm / spread(0) : 0.0;
  if (thickness_mm < options.min_thickness_mm ||
      relative < options.min_relative_thickness) {
    std::ostringstream message;
    message.precision(3);
    if (dimension == 1) {
      message << "the points are nearly collinear: their RMS distance from the "
                 "best-fit line is "
              << thickness_mm << " mm (" << 100.0 * relative << " % of their "
              << spread(0) << " mm RMS spread along it; at least "
              << options.min_thickness_mm << " mm and "
              << 100.0 * options.min_relative_thickness
              << " % are needed), so the rotation about that line is "
                 "undetermined; measure points that span a wide triangle, "
                 "e.g. several hundred mm apart in two directions";
    } else {
      message << "the 4 points are nearly coplanar: their RMS distance from "
                 "the best-fit plane is "
              << thickness_mm << " mm (" << 100.0 * relative << " % of their "
              << spread(0) << " mm RMS spread; at least "
              << options.min_thickness_mm << " mm and "
              << 100.0 * options.min_relative_thickness
              << " % are needed), so the 4x4 matrix of Eq. 2 is (nearly) "
                 "singular; measure one point well off the plane of the "
                 "other three (a tetrahedron, several hundred mm high), or use "
                 "the least-squares method, which needs only 3 non-collinear "
                 "points";
    }
    throw InvalidArgument(field, message.str());
  }
  return relative;
}

void FillResiduals(std::span<const Eigen::Vector3d> points_M,
                   std::span<const Eigen::Vector3d> points_S,
                   RobotCalibration& result) {
  result.residuals_mm.resize(points_M.size());
  double sum_squares = 0.0;
  result.max_residual_mm = 0.0;
  for (std::size_t i = 0; i < points_M.size(); ++i) {
    const double r = (result.X_SM * points_M[i] - points_S[i]).norm();
    result.residuals_mm[i] = r;
    sum_squares += r * r;
    result.max_residual_mm = std::max(result.max_residual_mm, r);
  }
  result.rms_mm = std::sqrt(sum_squares / static_cast<double>(points_M.size()));
}

}  // namespace

RobotCalibration CalibrateRobotsLeastSquares(
    std::span<const Eigen::Vector3d> points_M,
    std::span<const Eigen::Vector3d> points_S,
    const CalibrationOptions& options) {
  CheckCounts(points_M, points_S, 3, options.max_points,
              "the least-squares calibration");
  CheckPointSet(points_M, kMasterField, options);
  CheckPointSet(points_S, kSlaveField, options);
  RobotCalibration result;
  result.method = "least_squares";
  // Sequenced so that the master set is reported first.
  const double thickness_M = CheckThickness(points_M, kMasterField, 1, options);
  const double thickness_S = CheckThickness(points_S, kSlaveField, 1, options);
  result.relative_thickness = std::min(thickness_M, thickness_S);

  const Eigen::Vector3d c_M = Centroid(points_M);
  const Eigen::Vector3d c_S = Centroid(points_S);
  // H = Σ (p_M − c_M)(p_S − c_S)ᵀ; R_SM maximises tr(R_SM·H).
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < points_M.size(); ++i) {
    H += (points_M[i] - c_M) * (points_S[i] - c_S).transpose();
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  // Reflection guard: with 3 points (σ3 = 0), or noisy data, V·Uᵀ may be a
  // reflection; flipping the axis of the smallest singular value gives the best
  // proper rotation.
  Eigen::Vector3d d(1.0, 1.0, 1.0);
  if ((V * U.transpose()).determinant() < 0.0) d(2) = -1.0;
  const Eigen::Matrix3d R_SM = V * d.asDiagonal() * U.transpose();
  result.X_SM = MakeIsometry(R_SM, c_S - R_SM * c_M);
  FillResiduals(points_M, points_S, result);
  return result;
}

RobotCalibration CalibrateRobotsExact4Point(
    std::span<const Eigen::Vector3d> points_M,
    std::span<const Eigen::Vector3d> points_S,
    const CalibrationOptions& options) {
  CheckCounts(points_M, points_S, 4, options.max_points,
              "the exact 4-point calibration (seed 000 Eq. 1-3)");
  if (points_M.size() != 4) {
    std::ostringstream message;
    message
        << "the exact 4-point calibration (seed 000 Eq. 1-3) takes exactly 4 "
           "point pairs, got "
        << points_M.size() << "; use the least-squares method for more";
    throw InvalidArgument(kMasterField, message.str());
  }
  CheckPointSet(points_M, kMasterField, options);
  CheckPointSet(points_S, kSlaveField, options);
  RobotCalibration result;
  result.method = "exact_4_point";
  // Sequenced so that the master set is reported first.
  const double thickness_M = CheckThickness(points_M, kMasterField, 2, options);
  const double thickness_S = CheckThickness(points_S, kSlaveField, 2, options);
  result.relative_thickness = std::min(thickness_M, thickness_S);

  // Eq. 2: S = T·M with the homogeneous points as columns.
  Eigen::Matrix4d M = Eigen::Matrix4d::Ones();
  Eigen::Matrix4d S = Eigen::Matrix4d::Ones();
  for (int i = 0; i < 4; ++i) {
    M.block<3, 1>(0, i) = points_M[static_cast<std::size_t>(i)];
    S.block<3, 1>(0, i) = points_S[static_cast<std::size_t>(i)];
  }
  // Eq. 3: T = S·M⁻¹, solved as Mᵀ·Tᵀ = Sᵀ rather than with an explicit
  // inverse.
  const Eigen::Matrix4d T =
      M.transpose().fullPivLu().solve(S.transpose()).transpose();
  const Eigen::Matrix3d A = T.topLeftCorner<3, 3>();
  result.orthonormality_error =
      (A.transpose() * A - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const Eigen::Matrix3d R_SM = NearestRotation(A, kMasterField);
  result.X_SM =
      MakeIsometry(R_SM, Centroid(points_S) - R_SM * Centroid(points_M));
  FillResiduals(points_M, points_S, result);
  return result;
}

RobotCalibration CalibrateRobots(std::span<const Eigen::Vector3d> points_M,
                                 std::span<const Eigen::Vector3d> points_S,
                                 CalibrationMethod method,
                                 const CalibrationOptions& options) {
  switch (method) {
    case CalibrationMethod::kExact4Point:
      return CalibrateRobotsExact4Point(points_M, points_S, options);
    case CalibrationMethod::kLeastSquares:
      break;
  }
  return CalibrateRobotsLeastSquares(points_M, points_S, options);
}

Eigen::Isometry3d WorkpieceFrameFromPoints(
    const Eigen::Vector3d& origin_B, const Eigen::Vector3d& x_point_B,
    const Eigen::Vector3d& xy_point_B,
    const WorkpieceCalibrationOptions& options) {
  const std::pair<const char*, const Eigen::Vector3d*> inputs[] = {
      {"origin_mm", &origin_B},
      {"x_point_mm", &x_point_B},
      {"xy_point_mm", &xy_point_B}};
  for (const auto& [field, point] : inputs) {
    if (!point->allFinite()) {
      throw InvalidArgument(field,
                            "the point has a non-finite coordinate (NaN or "
                            "infinity): " +
                                Format(*point));
    }
  }
  const Eigen::Vector3d to_x = x_point_B - origin_B;
  const Eigen::Vector3d to_y = xy_point_B - origin_B;
  for (const auto& [field, offset] :
       {std::pair{"x_point_mm", &to_x}, std::pair{"xy_point_mm", &to_y}}) {
    if (offset->norm() < options.min_distance_mm) {
      std::ostringstream message;
      message << "the point is " << offset->norm()
              << " mm from the origin point, less than "
              << options.min_distance_mm
              << " mm: it cannot fix a direction; measure it farther from "
                 "the origin (100 mm or more is best)";
      throw InvalidArgument(field, message.str());
    }
  }
  // Eq. 5.
  const Eigen::Vector3d x = to_x.normalized();
  const Eigen::Vector3d y_prime = to_y.normalized();
  const Eigen::Vector3d z_unnormalised = x.cross(y_prime);
  const double sin_angle = z_unnormalised.norm();
  if (sin_angle < std::sin(options.min_angle_rad)) {
    std::ostringstream message;
    message << "the three points are nearly collinear: the angle at the origin "
               "between the x point and the xy point is "
            << kDegPerRad * std::atan2(sin_angle, x.dot(y_prime))
            << " deg; measure the xy point well off the x axis (ideally "
               "near 90 deg from it, on the +y side)";
    throw InvalidArgument("xy_point_mm", message.str());
  }
  const Eigen::Vector3d z = z_unnormalised / sin_angle;
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d R_BW;
  R_BW.col(0) = x;
  R_BW.col(1) = y;
  R_BW.col(2) = z;
  // Eq. 6/7.
  return MakeIsometry(R_BW, origin_B);
}

Eigen::Isometry3d WorkpieceInSlave(const Eigen::Isometry3d& X_SM,
                                   const Eigen::Isometry3d& X_MW) {
  return X_SM * X_MW;
}

Eigen::Isometry3d WorkpieceInMaster(const Eigen::Isometry3d& X_SM,
                                    const Eigen::Isometry3d& X_SW) {
  return X_SM.inverse(Eigen::Isometry) * X_SW;
}

}  // namespace utcell::geometry
