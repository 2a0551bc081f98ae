#include "engine/kinematics/rrpr.h"

#include <Eigen/LU>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/errors.h"

namespace utcell::kinematics {
namespace {

constexpr double kPi = 3.14159265358979323846;

double WrapPi(double a) {
  a = std::remainder(a, 2.0 * kPi);
  return a <= -kPi ? a + 2.0 * kPi : a;
}

// Terms of the tool offset in the (e_r, e_z) arm plane as functions of θ24:
// K = A·c24 − yk·s24 (radial), T = −A·s24 − yk·c24 (vertical); dK/dθ24 = T, dT
// = −K.
struct Offsets {
  double k;
  double t;
};

Offsets ToolOffsets(const RrprDesign& d, double theta24) {
  const double a = d.xk_mm + d.a4_mm;
  const double c = std::cos(theta24);
  const double s = std::sin(theta24);
  return {a * c - d.yk_mm * s, -a * s - d.yk_mm * c};
}

std::string TargetText(const RrprTask& x) {
  std::ostringstream os;
  os.precision(6);
  os << "target (X " << x(0) << " mm, Y " << x(1) << " mm, Z " << x(2)
     << " mm, phi " << x(3) << " rad)";
  return os.str();
}

}  // namespace

double RrprRho(const RrprModel& model, const RrprJoints& q) {
  const Offsets o = ToolOffsets(model.design, q(1) + q(3));
  return model.design.a1_mm + q(2) * std::sin(q(1)) + o.k;
}

RrprTask RrprForward(const RrprModel& model, const RrprJoints& q) {
  const RrprDesign& d = model.design;
  const Offsets o = ToolOffsets(d, q(1) + q(3));
  const double rho = d.a1_mm + q(2) * std::sin(q(1)) + o.k;
  const double c1 = std::cos(q(0));
  const double s1 = std::sin(q(0));
  return {rho * c1 - d.zk_mm * s1, rho * s1 + d.zk_mm * c1,
          q(2) * std::cos(q(1)) + o.t, q(1) + q(3) + d.phik_rad};
}

RrprIkResult RrprInverse(const RrprModel& model, const RrprTask& x,
                         RrprBranch branch) {
  const RrprDesign& d = model.design;
  RrprIkResult r;
  const double v2 = x(0) * x(0) + x(1) * x(1) - d.zk_mm * d.zk_mm;
  if (v2 < 0.0) {
    r.status = RrprIkResult::Status::kUnreachable;
    return r;
  }
  const double rho = (branch.rho_positive ? 1.0 : -1.0) * std::sqrt(v2);
  if (rho == 0.0 && d.zk_mm == 0.0) {
    r.status = RrprIkResult::Status::kSingular;
    return r;
  }
  // Eq. 5 with V = ρ.
  const double theta1 =
      std::atan2(x(1) * rho - x(0) * d.zk_mm, x(0) * rho + x(1) * d.zk_mm);
  const double theta24 = x(3) - d.phik_rad;
  const Offsets o = ToolOffsets(d, theta24);
  // Eq. 6: wx = d3·s2, −wy = d3·c2, with X·c1 + Y·s1 = ρ.
  const double wx = rho - d.a1_mm - o.k;
  const double wy = -(x(2) - o.t);
  const double d3 =
      (branch.d3_positive ? 1.0 : -1.0) * std::sqrt(wx * wx + wy * wy);
  if (std::abs(d3) <= 1e-12) {
    r.status = RrprIkResult::Status::kSingular;
    return r;
  }
  const double theta2 = std::atan2(wx / d3, -wy / d3);  // Eq. 7
  const double theta4 = WrapPi(theta24 - theta2);       // Eq. 8
  r.q = {theta1, theta2, d3, theta4};
  return r;
}

std::array<RrprIkResult, 4> RrprInverseAll(const RrprModel& model,
                                           const RrprTask& x) {
  return {RrprInverse(model, x, {true, true}),
          RrprInverse(model, x, {true, false}),
          RrprInverse(model, x, {false, true}),
          RrprInverse(model, x, {false, false})};
}

RrprJoints RrprInverseOrThrow(const RrprModel& model, const RrprTask& x,
                              const std::string& field) {
  const RrprIkResult r = RrprInverse(model, x);
  if (r.status == RrprIkResult::Status::kUnreachable) {
    std::ostringstream os;
    os << TargetText(x)
       << " is unreachable: X^2 + Y^2 = " << x(0) * x(0) + x(1) * x(1)
       << " mm^2 is below zk^2 = " << model.design.zk_mm * model.design.zk_mm
       << " mm^2 (Eq. 5 square root); move the target away from the axis";
    throw utcell::Infeasible(field, os.str());
  }
  if (r.status == RrprIkResult::Status::kSingular) {
    throw utcell::Infeasible(
        field, TargetText(x) +
                   " is singular (d3 = 0 or rho = 0): the inverse model "
                   "degenerates; keep the path off the singular varieties");
  }
  return r.q;
}

Eigen::Matrix4d RrprJacobian(const RrprModel& model, const RrprJoints& q) {
  const RrprDesign& d = model.design;
  const Offsets o = ToolOffsets(d, q(1) + q(3));
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
  const double d3 = q(2);
  const double rho = d.a1_mm + d3 * s2 + o.k;
  const double p = d3 * c2 + o.t;  // ∂ρ/∂θ2
  Eigen::Matrix4d j;
  j << -rho * s1 - d.zk_mm * c1, p * c1, s2 * c1, o.t * c1,  //
      rho * c1 - d.zk_mm * s1, p * s1, s2 * s1, o.t * s1,    //
      0.0, -d3 * s2 - o.k, c2, -o.k,                         //
      0.0, 1.0, 0.0, 1.0;
  return j;
}

Eigen::Matrix4d RrprJacobianDot(const RrprModel& model, const RrprJoints& q,
                                const RrprJoints& qd) {
  const RrprDesign& d = model.design;
  const Offsets o = ToolOffsets(d, q(1) + q(3));
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
  const double d3 = q(2);
  const double w1 = qd(0), w2 = qd(1), v3 = qd(2), w24 = qd(1) + qd(3);
  const double rho = d.a1_mm + d3 * s2 + o.k;
  const double p = d3 * c2 + o.t;
  const double kdot = o.t * w24;
  const double tdot = -o.k * w24;
  const double rho_dot = p * w2 + s2 * v3 + o.t * qd(3);
  const double p_dot = v3 * c2 - d3 * s2 * w2 + tdot;
  Eigen::Matrix4d jd;
  jd << -rho_dot * s1 - rho * c1 * w1 + d.zk_mm * s1 * w1,
      p_dot * c1 - p * s1 * w1, c2 * w2 * c1 - s2 * s1 * w1,
      tdot * c1 - o.t * s1 * w1,  //
      rho_dot * c1 - rho * s1 * w1 - d.zk_mm * c1 * w1,
      p_dot * s1 + p * c1 * w1, c2 * w2 * s1 + s2 * c1 * w1,
      tdot * s1 + o.t * c1 * w1,                             //
      0.0, -v3 * s2 - d3 * c2 * w2 - kdot, -s2 * w2, -kdot,  //
      0.0, 0.0, 0.0, 0.0;
  return jd;
}

double RrprJacobianDeterminant(const RrprModel& model, const RrprJoints& q) {
  return -RrprRho(model, q) * q(2);
}

RrprTask RrprTaskVelocity(const RrprModel& model, const RrprJoints& q,
                          const RrprJoints& qd) {
  return RrprJacobian(model, q) * qd;
}

RrprTask RrprTaskAcceleration(const RrprModel& model, const RrprJoints& q,
                              const RrprJoints& qd, const RrprJoints& qdd) {
  return RrprJacobianDot(model, q, qd) * qd + RrprJacobian(model, q) * qdd;
}

namespace {
void ThrowIfSingular(const RrprModel& model, const RrprJoints& q,
                     const std::string& field) {
  const double det = RrprJacobianDeterminant(model, q);
  if (std::abs(det) < 1e-9) {
    std::ostringstream os;
    os << "the configuration (theta1 " << q(0) << ", theta2 " << q(1) << ", d3 "
       << q(2) << " mm, theta4 " << q(3) << ") is singular (det J = " << det
       << " mm^2); no finite joint velocity follows the requested task motion";
    throw utcell::Infeasible(field, os.str());
  }
}
}  // namespace

RrprJoints RrprJointVelocity(const RrprModel& model, const RrprJoints& q,
                             const RrprTask& xd, const std::string& field) {
  ThrowIfSingular(model, q, field);
  return RrprJacobian(model, q).partialPivLu().solve(xd);
}

RrprJoints RrprJointAcceleration(const RrprModel& model, const RrprJoints& q,
                                 const RrprJoints& qd, const RrprTask& xdd,
                                 const std::string& field) {
  ThrowIfSingular(model, q, field);
  const RrprTask rhs = xdd - RrprJacobianDot(model, q, qd) * qd;
  return RrprJacobian(model, q).partialPivLu().solve(rhs);
}

double RrprType1SingularD3(const RrprModel& model, double theta2_rad,
                           double theta4_rad) {
  const RrprDesign& d = model.design;
  const Offsets o = ToolOffsets(d, theta2_rad + theta4_rad);
  const double s2 = std::sin(theta2_rad);
  const double num = -(d.a1_mm + o.k);
  if (s2 == 0.0)
    return num >= 0.0 ? std::numeric_limits<double>::infinity()
                      : -std::numeric_limits<double>::infinity();
  return num / s2;
}

RrprType2Circle RrprType2CircleAt(const RrprModel& model, double phi_rad) {
  const RrprDesign& d = model.design;
  const Offsets o = ToolOffsets(d, phi_rad - d.phik_rad);
  const double rho0 = d.a1_mm + o.k;
  return {std::sqrt(rho0 * rho0 + d.zk_mm * d.zk_mm), o.t};
}

RrprSingularityDistance RrprSingularityDistances(const RrprModel& model,
                                                 const RrprJoints& q) {
  RrprSingularityDistance out;
  out.rho_mm = std::abs(RrprRho(model, q));
  out.d3_mm = std::abs(q(2));
  const RrprTask x = RrprForward(model, q);
  const double rxy = std::hypot(x(0), x(1));
  out.type1_task_mm = std::abs(rxy - std::abs(model.design.zk_mm));
  const RrprType2Circle c = RrprType2CircleAt(model, x(3));
  out.type2_task_mm = std::hypot(rxy - c.radius_mm, x(2) - c.z_mm);
  return out;
}

bool RrprWithinLimits(const RrprModel& model, const RrprJoints& q) {
  return (q.array() >= model.lower.array()).all() &&
         (q.array() <= model.upper.array()).all();
}

}  // namespace utcell::kinematics
