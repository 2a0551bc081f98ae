#pragma once

// The 4-DoF RRPR pipe-weld manipulator of seed 001 (Švejda, "New robotic
// architecture for NDT applications"): direct and inverse geometric model,
// Jacobian and its time derivative, instantaneous kinematics, and the two
// singularity types.
//
// Frame B is the manipulator base: z_B is the axis of θ1 (the axis of the pipe
// the manipulator rides on), θ1 = 0 along x_B. Joint vector Q = [θ1 rad, θ2
// rad, d3 mm, θ4 rad]; task vector X = [X mm, Y mm, Z mm, φ rad] is the
// transducer point in B and the transducer's rotation φ = θ2 + θ4 + φk about
// the tangent axis e_t = (−s1, c1, 0).
//
// The model re-derived from the chain (and checked against the seed's Eq.
// 1–18):
//   ρ = a1 + d3·s2 + A·c24 − yk·s24,  A = xk + a4,  θ24 = θ2 + θ4
//   X = ρ·c1 − zk·s1,  Y = ρ·s1 + zk·c1,  Z = d3·c2 − A·s24 − yk·c24,  φ = θ24
//   + φk.
// Corrections to the extracted seed text (each checked by rrpr_test.cc):
//  - ξ lists "a2"; no a2 appears in any equation: the parameters are a1, a4 (ξ
//  =
//    [a1, a4, xk, yk, zk, φk]).
//  - Eq. 3 reads "(…+d3)s2 − (…)s2"; the first factor is c2 (j33 = c2 in Eq. 11
//  and
//    Z(θ2) must be a rotation in the (ρ, Z) plane).
//  - Eq. 11 j24 carries a duplicated "− xk c̄124 + xk c124" tail; j24 = ∂Y/∂θ4
//  has none.
//  - det J = −ρ·d3 exactly (Eq. 14 is P·d3 = 0 with P ∝ ρ), so type 1 (Eq. 15)
//  is ρ = 0.
//  - Eq. 18: "X² + Y² = r" holds with r the squared radius (r = ρ0² + zk²), not
//  the
//    radius; "φh" there is φk.
// The transducer frame E: x_E = cos φ·e_r − sin φ·e_z, y_E = −sin φ·e_r − cos
// φ·e_z, z_E = e_t, with e_r = (c1, s1, 0); the beam points along y_E (φ = 0:
// straight down).

#include <Eigen/Core>
#include <array>
#include <string>

namespace utcell::kinematics {

/// [θ1 rad, θ2 rad, d3 mm, θ4 rad].
using RrprJoints = Eigen::Vector4d;
/// [X mm, Y mm, Z mm, φ rad] in the base frame B.
using RrprTask = Eigen::Vector4d;

/// The design vector ξ of seed 001 (lengths in mm).
struct RrprDesign {
  double a1_mm = 0.0;
  double a4_mm = 0.0;
  double xk_mm = 0.0;
  double yk_mm = 0.0;
  double zk_mm = 0.0;
  double phik_rad = 0.0;
};

/// The fixed description of one manipulator: design and joint limits (same
/// units as Q).
struct RrprModel {
  RrprDesign design;
  RrprJoints lower{-4.0 * 3.14159265358979323846, -3.14159265358979323846, 0.0,
                   -3.14159265358979323846};
  RrprJoints upper{4.0 * 3.14159265358979323846, 3.14159265358979323846, 1000.0,
                   3.14159265358979323846};
};

/// One of the four inverse branches (Eq. 5–6): sign of ρ (V in Eq. 5) and of
/// d3.
struct RrprBranch {
  bool rho_positive = true;
  bool d3_positive = true;
};

/// Outcome of one inverse solve; `q` is meaningful only when status is kOk.
struct RrprIkResult {
  enum class Status { kOk, kUnreachable, kSingular };
  Status status = Status::kOk;
  RrprJoints q = RrprJoints::Zero();
};

/// Direct geometric model (Eq. 1–4, Eq. 3 corrected). Never throws.
RrprTask RrprForward(const RrprModel& model, const RrprJoints& q);

/// ρ: the signed distance along e_r of the arm plane from the θ1 axis (mm).
double RrprRho(const RrprModel& model, const RrprJoints& q);

/// Closed-form inverse (Eq. 5–8) on one branch. kUnreachable when X² + Y² < zk²
/// (negative square root in Eq. 5), kSingular when d3 = 0 (Eq. 7 divides by d3)
/// or ρ = 0 (θ1 undefined when also zk = 0). θ2, θ4 wrapped to (−π, π]. Never
/// throws.
RrprIkResult RrprInverse(const RrprModel& model, const RrprTask& x,
                         RrprBranch branch = {});

/// All four branches in the order (+ρ,+d3), (+ρ,−d3), (−ρ,+d3), (−ρ,−d3).
std::array<RrprIkResult, 4> RrprInverseAll(const RrprModel& model,
                                           const RrprTask& x);

/// The physical branch (ρ > 0, d3 > 0). Throws utcell::Infeasible(field, …)
/// naming the target when it is unreachable or singular.
RrprJoints RrprInverseOrThrow(const RrprModel& model, const RrprTask& x,
                              const std::string& field);

/// Analytic Jacobian ∂X/∂Q (Eq. 11); columns θ1, θ2, d3, θ4; rows X, Y, Z, φ.
Eigen::Matrix4d RrprJacobian(const RrprModel& model, const RrprJoints& q);

/// dJ/dt along joint velocity qd (the seed omits it for its size; derived
/// here).
Eigen::Matrix4d RrprJacobianDot(const RrprModel& model, const RrprJoints& q,
                                const RrprJoints& qd);

/// det J = −ρ·d3 (mm²).
double RrprJacobianDeterminant(const RrprModel& model, const RrprJoints& q);

/// Forward instantaneous kinematics (Eq. 9): Ẋ = J·Q̇ and Ẍ = J̇·Q̇ + J·Q̈.
RrprTask RrprTaskVelocity(const RrprModel& model, const RrprJoints& q,
                          const RrprJoints& qd);
RrprTask RrprTaskAcceleration(const RrprModel& model, const RrprJoints& q,
                              const RrprJoints& qd, const RrprJoints& qdd);

/// Inverse instantaneous kinematics (Eq. 10): Q̇ = J⁻¹·Ẋ, Q̈ = J⁻¹(Ẍ − J̇·Q̇).
/// Throws utcell::Infeasible(field, …) when |det J| < 1e-9 mm² (a singular
/// configuration).
RrprJoints RrprJointVelocity(const RrprModel& model, const RrprJoints& q,
                             const RrprTask& xd, const std::string& field);
RrprJoints RrprJointAcceleration(const RrprModel& model, const RrprJoints& q,
                                 const RrprJoints& qd, const RrprTask& xdd,
                                 const std::string& field);

/// Eq. 15: the d3 of the type-1 singularity (ρ = 0) for given θ2, θ4. Requires
/// sin θ2 ≠ 0; returns ±inf otherwise (no finite d3 puts the arm on the axis).
double RrprType1SingularD3(const RrprModel& model, double theta2_rad,
                           double theta4_rad);

/// The type-2 variety (d3 = 0, Eq. 18) for orientation φ: the circle X² + Y² =
/// radius², Z = z.
struct RrprType2Circle {
  double radius_mm = 0.0;
  double z_mm = 0.0;
};
RrprType2Circle RrprType2CircleAt(const RrprModel& model, double phi_rad);

/// Distances to the two singular varieties. Joint-space measures |ρ| and |d3|
/// (the factors of det J) and the Euclidean task-space distances, at the same
/// φ, to the type-1 cylinder X² + Y² = zk² (Eq. 17) and the type-2 circle (Eq.
/// 18).
struct RrprSingularityDistance {
  double rho_mm = 0.0;
  double d3_mm = 0.0;
  double type1_task_mm = 0.0;
  double type2_task_mm = 0.0;
  /// min(|ρ|, |d3|): the measure the weld planner holds above its margin.
  double min_mm() const { return rho_mm < d3_mm ? rho_mm : d3_mm; }
};
RrprSingularityDistance RrprSingularityDistances(const RrprModel& model,
                                                 const RrprJoints& q);

/// True when q is within [lower, upper] (θ1..θ4 compared as given, no
/// wrapping).
bool RrprWithinLimits(const RrprModel& model, const RrprJoints& q);

}  // namespace utcell::kinematics
