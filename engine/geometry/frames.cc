#include "engine/geometry/frames.h"

#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <string>

#include "engine/core/errors.h"

namespace utcell::geometry {

Eigen::Isometry3d MakeIsometry(const Eigen::Matrix3d& R_AB,
                               const Eigen::Vector3d& p_AB) {
  Eigen::Isometry3d X_AB = Eigen::Isometry3d::Identity();
  X_AB.linear() = R_AB;
  X_AB.translation() = p_AB;
  return X_AB;
}

bool IsRotation(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) return false;
  const double orthonormality_error =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthonormality_error <= tolerance &&
         std::abs(R.determinant() - 1.0) <= tolerance;
}

Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& A,
                                std::string_view field) {
  if (!A.allFinite()) {
    throw InvalidArgument(
        std::string(field),
        "the matrix has a non-finite entry (NaN or infinity); "
        "give finite numbers");
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(
      A, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Vector3d& sigma = svd.singularValues();
  // With rank < 2 whole families of rotations are equally near; refuse rather
  // than pick one arbitrarily.
  if (!(sigma(1) > 1e-12 * sigma(0))) {
    std::ostringstream message;
    message
        << "the 3x3 matrix has rank < 2 (singular values " << sigma(0) << ", "
        << sigma(1) << ", " << sigma(2)
        << "), so no rotation is nearest to it; give a matrix whose columns "
           "are (nearly) orthonormal axes";
    throw InvalidArgument(std::string(field), message.str());
  }
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  Eigen::Vector3d d(1.0, 1.0, 1.0);
  if ((U * V.transpose()).determinant() < 0.0) d(2) = -1.0;
  return U * d.asDiagonal() * V.transpose();
}

Eigen::Isometry3d IsometryFromMatrix(const Eigen::Matrix4d& T,
                                     std::string_view field, double tolerance) {
  const std::string name(field);
  if (!T.allFinite()) {
    throw InvalidArgument(name,
                          "the 4x4 matrix has a non-finite entry (NaN or "
                          "infinity); give finite numbers");
  }
  const Eigen::RowVector4d last_row = T.row(3);
  if ((last_row - Eigen::RowVector4d(0, 0, 0, 1)).cwiseAbs().maxCoeff() >
      tolerance) {
    std::ostringstream message;
    message << "the last row of a homogeneous transform must be [0, 0, 0, 1], "
               "got ["
            << last_row(0) << ", " << last_row(1) << ", " << last_row(2) << ", "
            << last_row(3) << "]";
    throw InvalidArgument(name, message.str());
  }
  const Eigen::Matrix3d R = T.topLeftCorner<3, 3>();
  const double orthonormality_error =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (orthonormality_error > tolerance) {
    std::ostringstream message;
    message << "the upper-left 3x3 block is not orthonormal (max |RᵀR − I| = "
            << orthonormality_error << ", tolerance " << tolerance
            << "); give a rotation matrix with unit, mutually perpendicular "
               "columns";
    throw InvalidArgument(name, message.str());
  }
  const double det = R.determinant();
  if (std::abs(det - 1.0) > tolerance) {
    std::ostringstream message;
    message << "the upper-left 3x3 block has determinant " << det
            << ", not +1: it is a reflection, not a rotation (a left-handed "
               "frame); flip the sign of one axis";
    throw InvalidArgument(name, message.str());
  }
  return MakeIsometry(NearestRotation(R, field), T.topRightCorner<3, 1>());
}

double AngleBetween(const Eigen::Matrix3d& R_a, const Eigen::Matrix3d& R_b) {
  const Eigen::Matrix3d R = R_a.transpose() * R_b;
  // (R − Rᵀ)/2 is sin θ times the skew matrix of the unit axis.
  const Eigen::Vector3d sin_axis(0.5 * (R(2, 1) - R(1, 2)),
                                 0.5 * (R(0, 2) - R(2, 0)),
                                 0.5 * (R(1, 0) - R(0, 1)));
  const double cos_angle = 0.5 * (R.trace() - 1.0);
  return std::atan2(sin_axis.norm(), cos_angle);
}

}  // namespace utcell::geometry
