#pragma once

// X-Y-Z Euler angles of seed 000 §3, Eq. 15–21: R = Rx(α)·Ry(β)·Rz(γ), the
// convention of the Stäubli controllers. Radians here; degrees only at the API.

#include <Eigen/Core>

namespace utcell::geometry {

/// X-Y-Z Euler angles (rad): R = Rx(alpha)·Ry(beta)·Rz(gamma).
struct EulerXyz {
  double alpha_rad = 0.0;
  double beta_rad = 0.0;
  double gamma_rad = 0.0;
};

/// Below this value of cos β = √(r23² + r33²) the decomposition takes the
/// singular branch of Eq. 20–21 (β = ±90°, only α + γ, resp. γ − α, is
/// defined): α is set to 0 and the whole rotation about the tool axis goes into
/// γ, exactly as Eq. 21 does.
/// For an exact gimbal-lock rotation r23 and r33 are rounding noise (~1e-16),
/// so 1e-12 takes the branch only for (numerically) exact gimbal lock. Just
/// above it α is poorly determined (error ~1e-16 / cos β), but the angles still
/// rebuild R to rounding error because γ is computed from that α (see
/// EulerXyzFromRotation).
inline constexpr double kEulerSingularCosBeta = 1e-12;

/// Eq. 15: the rotation Rx(α)·Ry(β)·Rz(γ). Any finite angles.
Eigen::Matrix3d RotationFromEulerXyz(const EulerXyz& angles);

/// Eq. 17–21: angles with β ∈ [−π/2, π/2] (cos β ≥ 0, the positive root of Eq.
/// 17), α, γ ∈ (−π, π]. Precondition: R is a rotation (orthonormal, det +1; see
/// IsRotation) — not checked, this runs per trajectory point.
///
/// α = atan2(−r23, r33) and β = atan2(r13, √(r23² + r33²)) are Eq. 19 as
/// written. γ is Eq. 19's atan2(−r12, r11) (the paper prints −r21, a typo: r12
/// = −cβ·sγ, r11 = cβ·cγ) evaluated in a form that does not divide by cos β:
/// with cα, sα from the first column of Rx(α)ᵀ·R, γ = atan2(cα·r21 + sα·r31,
/// cα·r22 + sα·r32), the (2,1) and (2,2) entries of Ry(β)·Rz(γ) = Rx(α)ᵀ·R.
/// Both forms are equal for an exact rotation; this one stays consistent with α
/// when cos β → 0, so the angles rebuild R to rounding error even next to
/// gimbal lock, and with α = 0 it *is* Eq. 21's γ = atan2(r21, r22). Never
/// returns NaN for finite input.
EulerXyz EulerXyzFromRotation(const Eigen::Matrix3d& R);

/// True when R is in the singular branch of Eq. 20 (cos β <
/// kEulerSingularCosBeta).
bool IsEulerXyzSingular(const Eigen::Matrix3d& R);

}  // namespace utcell::geometry
