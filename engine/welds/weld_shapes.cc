#include "engine/welds/weld_shapes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <sstream>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::welds {
namespace {

constexpr double kPi = 3.14159265358979323846;

using Eigen::Vector3d;

Vector3d Radial(double a) { return {std::cos(a), std::sin(a), 0.0}; }

// The outward normal of V2 at p, divided by r2, is (x'·x_local + e_z·(Z −
// z0k)).
Vector3d BranchInwardNormal(const BranchWeld& w, const Vector3d& p) {
  const Vector3d xl(std::cos(w.gamma_rad), std::sin(w.gamma_rad), 0.0);
  const Vector3d n = xl * xl.dot(p) + Vector3d(0.0, 0.0, p.z() - w.z0k_mm);
  return -n.normalized();
}

}  // namespace

void ValidateWeld(const WeldShape& weld) {
  std::visit(
      [](const auto& w) {
        using T = std::decay_t<decltype(w)>;
        if constexpr (std::is_same_v<T, CircumferentialWeld>) {
          RequirePositive(w.radius_mm, "weld.radius_mm",
                          " must be a positive finite length");
          RequireFinite(w.z_mm, "weld.z_mm");
        } else if constexpr (std::is_same_v<T, LongitudinalWeld>) {
          RequirePositive(w.radius_mm, "weld.radius_mm",
                          " must be a positive finite length");
          RequirePositive(w.length_mm, "weld.length_mm",
                          " must be a positive finite length");
          RequireFinite(w.azimuth_rad, "weld.azimuth_rad");
          RequireFinite(w.z_start_mm, "weld.z_start_mm");
        } else if constexpr (std::is_same_v<T, ElbowWeld>) {
          RequirePositive(w.radius_mm, "weld.radius_mm",
                          " must be a positive finite length");
          RequirePositive(w.bend_radius_mm, "weld.bend_radius_mm",
                          " must be a positive finite length");
          RequireFinite(w.z_mm, "weld.z_mm");
          RequireFinite(w.bend_azimuth_rad, "weld.bend_azimuth_rad");
          if (w.bend_radius_mm <= w.radius_mm) {
            std::ostringstream os;
            os << "bend radius " << w.bend_radius_mm
               << " mm must exceed the pipe radius " << w.radius_mm << " mm";
            throw utcell::InvalidArgument("weld.bend_radius_mm", os.str());
          }
        } else {
          RequirePositive(w.r1_mm, "weld.r1_mm",
                          " must be a positive finite length");
          RequirePositive(w.r2_mm, "weld.r2_mm",
                          " must be a positive finite length");
          RequireFinite(w.z0k_mm, "weld.z0k_mm");
          RequireFinite(w.gamma_rad, "weld.gamma_rad");
          if (w.r1_mm >= w.r2_mm) {
            std::ostringstream os;
            os << "branch radius r1 = " << w.r1_mm
               << " mm must be below the main pipe radius r2 = " << w.r2_mm
               << " mm (seed 001 assumes R1 <= R2; R1 = R2 makes the weld a "
                  "non-smooth Steinmetz curve)";
            throw utcell::InvalidArgument("weld.r1_mm", os.str());
          }
        }
      },
      weld);
}

CurvePoint BranchWeldPoint(const BranchWeld& w, double phi) {
  const double r1 = w.r1_mm, r2 = w.r2_mm;
  const double a = phi + w.gamma_rad;
  const double c = std::cos(phi);
  // Eq. 19's root argument R2² − R1² + R1²·sin²φ = R2² − R1²·cos²φ.
  const double q = r2 * r2 - r1 * r1 * c * c;
  const double dq = r1 * r1 * std::sin(2.0 * phi);
  const double ddq = 2.0 * r1 * r1 * std::cos(2.0 * phi);
  const double sq = std::sqrt(q);
  CurvePoint out;
  out.p = Vector3d(r1 * std::cos(a), r1 * std::sin(a), sq + w.z0k_mm);
  out.dp = Vector3d(-r1 * std::sin(a), r1 * std::cos(a), dq / (2.0 * sq));
  out.ddp = Vector3d(-r1 * std::cos(a), -r1 * std::sin(a),
                     ddq / (2.0 * sq) - dq * dq / (4.0 * q * sq));
  out.normal = BranchInwardNormal(w, out.p);
  return out;
}

CurvePoint BranchSweepPoint(const BranchWeld& w, double phi, double psi) {
  const double ac = std::max(std::abs(std::cos(phi)), 1e-12);
  const double a = w.r2_mm, b = w.r2_mm / ac;
  const Vector3d dir = Radial(phi + w.gamma_rad);
  const Vector3d ez(0.0, 0.0, 1.0);
  const double s = std::sin(psi), c = std::cos(psi);
  CurvePoint out;
  out.p = b * s * dir + (a * c + w.z0k_mm) * ez;
  out.dp = b * c * dir - a * s * ez;
  out.ddp = -b * s * dir - a * c * ez;
  out.normal = BranchInwardNormal(w, out.p);
  return out;
}

Curve WeldCurve(const WeldShape& weld) {
  return std::visit(
      [](const auto& w) -> Curve {
        using T = std::decay_t<decltype(w)>;
        if constexpr (std::is_same_v<T, CircumferentialWeld> ||
                      std::is_same_v<T, ElbowWeld>) {
          const double r = w.radius_mm, z = w.z_mm;
          return {[r, z](double u) {
                    CurvePoint c;
                    const Vector3d e = Radial(u);
                    c.p = r * e + Vector3d(0, 0, z);
                    c.dp = Vector3d(-r * std::sin(u), r * std::cos(u), 0.0);
                    c.ddp = -r * e;
                    c.normal = -e;
                    return c;
                  },
                  r};
        } else if constexpr (std::is_same_v<T, LongitudinalWeld>) {
          const LongitudinalWeld lw = w;
          return {[lw](double u) {
                    CurvePoint c;
                    const Vector3d e = Radial(lw.azimuth_rad);
                    c.p = lw.radius_mm * e + Vector3d(0, 0, lw.z_start_mm + u);
                    c.dp = Vector3d(0, 0, 1);
                    c.normal = -e;
                    return c;
                  },
                  1.0};
        } else {
          const BranchWeld bw = w;
          return {[bw](double u) { return BranchWeldPoint(bw, u); }, bw.r1_mm};
        }
      },
      weld);
}

WeldRange DefaultWeldRange(const WeldShape& weld) {
  if (const auto* lw = std::get_if<LongitudinalWeld>(&weld)) {
    return {0.0, lw->length_mm, false};
  }
  return {0.0, 2.0 * kPi, true};
}

double SweepStart(const WeldShape& weld, double u) {
  if (const auto* bw = std::get_if<BranchWeld>(&weld)) {
    // On the weld b·sinψ = r1, cosψ = (Z − z0k)/r2 > 0.
    return std::asin(bw->r1_mm * std::abs(std::cos(u)) / bw->r2_mm);
  }
  return 0.0;
}

Curve SweepCurve(const WeldShape& weld, double u) {
  return std::visit(
      [u](const auto& w) -> Curve {
        using T = std::decay_t<decltype(w)>;
        if constexpr (std::is_same_v<T, CircumferentialWeld>) {
          const CircumferentialWeld cw = w;
          return {[cw, u](double v) {
                    CurvePoint c;
                    const Vector3d e = Radial(u);
                    c.p = cw.radius_mm * e + Vector3d(0, 0, cw.z_mm + v);
                    c.dp = Vector3d(0, 0, 1);
                    c.normal = -e;
                    return c;
                  },
                  1.0};
        } else if constexpr (std::is_same_v<T, LongitudinalWeld>) {
          const LongitudinalWeld lw = w;
          const double z = lw.z_start_mm + u;
          return {[lw, z](double v) {
                    CurvePoint c;
                    const double r = lw.radius_mm;
                    const double a = lw.azimuth_rad + v / r;
                    const Vector3d e = Radial(a);
                    c.p = r * e + Vector3d(0, 0, z);
                    c.dp = Vector3d(-std::sin(a), std::cos(a), 0.0);
                    c.ddp = -e / r;
                    c.normal = -e;
                    return c;
                  },
                  1.0};
        } else if constexpr (std::is_same_v<T, ElbowWeld>) {
          const ElbowWeld ew = w;
          return {[ew, u](double v) {
                    CurvePoint c;
                    const Vector3d eb = Radial(ew.bend_azimuth_rad);
                    const Vector3d ez(0, 0, 1);
                    const Vector3d ep = ez.cross(eb);
                    const double ca = std::cos(u - ew.bend_azimuth_rad);
                    const double sa = std::sin(u - ew.bend_azimuth_rad);
                    if (v <= 0.0) {
                      const Vector3d e = Radial(u);
                      c.p = ew.radius_mm * e + Vector3d(0, 0, ew.z_mm + v);
                      c.dp = ez;
                      c.normal = -e;
                      return c;
                    }
                    // Torus side: the meridian is a circle of radius R_b −
                    // r·cos(u − β) about the bend centre, so v/(R_b − r·cos) is
                    // the bend angle.
                    const double rho = ew.bend_radius_mm - ew.radius_mm * ca;
                    const double t = v / rho;
                    const Vector3d n_t = std::cos(t) * eb - std::sin(t) * ez;
                    const Vector3d centre =
                        ew.bend_radius_mm * eb + ew.z_mm * ez;
                    c.p = centre - rho * n_t + ew.radius_mm * sa * ep;
                    c.dp = std::sin(t) * eb + std::cos(t) * ez;
                    c.ddp = n_t / rho;
                    c.normal = -(ca * n_t + sa * ep);
                    return c;
                  },
                  1.0};
        } else {
          const BranchWeld bw = w;
          return {[bw, u](double v) { return BranchSweepPoint(bw, u, v); },
                  bw.r2_mm};
        }
      },
      weld);
}

}  // namespace utcell::welds
