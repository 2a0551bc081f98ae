#include "engine/geometry/euler.h"

#include <cmath>

namespace utcell::geometry {

Eigen::Matrix3d RotationFromEulerXyz(const EulerXyz& angles) {
  const double ca = std::cos(angles.alpha_rad), sa = std::sin(angles.alpha_rad);
  const double cb = std::cos(angles.beta_rad), sb = std::sin(angles.beta_rad);
  const double cg = std::cos(angles.gamma_rad), sg = std::sin(angles.gamma_rad);
  Eigen::Matrix3d R;
  // The expanded product of Eq. 15.
  R << cb * cg, -cb * sg, sb,                                     //
      sa * sb * cg + ca * sg, -sa * sb * sg + ca * cg, -sa * cb,  //
      -ca * sb * cg + sa * sg, ca * sb * sg + sa * cg, ca * cb;
  return R;
}

EulerXyz EulerXyzFromRotation(const Eigen::Matrix3d& R) {
  // Eq. 18, the positive root: β ∈ [−π/2, π/2].
  // sqrt, not hypot: entries of a rotation are bounded by 1, and hypot is slow.
  const double cos_beta = std::sqrt(R(1, 2) * R(1, 2) + R(2, 2) * R(2, 2));
  double ca = 1.0, sa = 0.0;
  EulerXyz angles;
  if (cos_beta >= kEulerSingularCosBeta) {
    // (r33, −r23) = cos β·(cα, sα): cα, sα without calling cos/sin.
    ca = R(2, 2) / cos_beta;
    sa = -R(1, 2) / cos_beta;
    angles.alpha_rad = std::atan2(-R(1, 2), R(2, 2));
  }
  // Singular branch (Eq. 21): α = 0, ca = 1, sa = 0 as initialised.
  // atan2 instead of asin(r13): no domain error when |r13| rounds above 1.
  angles.beta_rad = std::atan2(R(0, 2), cos_beta);
  angles.gamma_rad =
      std::atan2(ca * R(1, 0) + sa * R(2, 0), ca * R(1, 1) + sa * R(2, 1));
  return angles;
}

bool IsEulerXyzSingular(const Eigen::Matrix3d& R) {
  return std::sqrt(R(1, 2) * R(1, 2) + R(2, 2) * R(2, 2)) <
         kEulerSingularCosBeta;
}

}  // namespace utcell::geometry
