#include "engine/welds/elbow_wall.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace utcell::welds {
namespace {

using Eigen::Vector3d;

constexpr double kPi = 3.14159265358979323846;
constexpr double kEps = 1e-9;

struct Axes {
  Vector3d eb, ep, ez, centre;
};

Axes AxesOf(const ElbowWall& w) {
  Axes a;
  a.eb =
      Vector3d(std::cos(w.bend_azimuth_rad), std::sin(w.bend_azimuth_rad), 0.0);
  a.ez = Vector3d::UnitZ();
  a.ep = a.ez.cross(a.eb);
  a.centre = w.bend_radius_mm * a.eb + w.z_mm * a.ez;
  return a;
}

// The centre line's point nearest x (the foot of x's normal through the
// surfaces): no trigonometry, for the ray search.
Vector3d CentreFoot(const ElbowWall& w, const Axes& ax, const Vector3d& x) {
  const Vector3d q = x - ax.centre;
  const double a = -q.dot(ax.eb), b = q.dot(ax.ez);
  if (b < 0.0) return Vector3d(0.0, 0.0, x.z());
  if (a > 0.0) {
    const double h = std::sqrt(a * a + b * b);
    return ax.centre + (w.bend_radius_mm / h) * (-a * ax.eb + b * ax.ez);
  }
  return ax.centre + w.bend_radius_mm * ax.ez - a * ax.eb;
}

}  // namespace

ElbowWall ElbowWallOf(const ElbowWeld& weld, double wall_mm) {
  return {weld.radius_mm, weld.radius_mm - wall_mm, weld.bend_radius_mm,
          weld.z_mm, weld.bend_azimuth_rad};
}

ElbowPoint LocateInElbow(const ElbowWall& w, const Vector3d& x) {
  const Axes ax = AxesOf(w);
  const Vector3d q = x - ax.centre;
  // In the bend plane: a towards the tube's centre at t = 0 from C, b up.
  const double a = -q.dot(ax.eb), b = q.dot(ax.ez), e = q.dot(ax.ep);
  ElbowPoint out;
  double along_nt = 0.0;  // the radial vector's component along n_t
  Vector3d nt = ax.eb;
  if (b < 0.0) {
    // The straight pipe: the centre line is z_B.
    out.piece = 0;
    out.beyond_mm = b;
    along_nt = w.bend_radius_mm - a;
  } else if (a > 0.0) {
    out.piece = 1;
    out.bend_rad = std::atan2(b, a);
    along_nt = w.bend_radius_mm - std::sqrt(a * a + b * b);
    nt = std::cos(out.bend_rad) * ax.eb - std::sin(out.bend_rad) * ax.ez;
  } else {
    // The outlet: its axis leaves C + R_b·e_z along e_b.
    out.piece = 2;
    out.bend_rad = kElbowBendRad;
    out.beyond_mm = -a;
    along_nt = w.bend_radius_mm - b;
    nt = -ax.ez;
  }
  out.distance_mm = std::sqrt(along_nt * along_nt + e * e);
  out.alpha_rad = std::atan2(e, along_nt);
  out.radial = std::cos(out.alpha_rad) * nt + std::sin(out.alpha_rad) * ax.ep;
  return out;
}

double ElbowOffset(const ElbowWall& w, const ElbowPoint& p) {
  if (p.piece == 0) return p.beyond_mm;
  const double rho =
      w.bend_radius_mm - w.outer_radius_mm * std::cos(p.alpha_rad);
  return rho * p.bend_rad + (p.piece == 2 ? p.beyond_mm : 0.0);
}

Vector3d ElbowWeldCoordinates(const ElbowWall& w, const Vector3d& x) {
  const ElbowPoint p = LocateInElbow(w, x);
  double u = std::fmod(p.alpha_rad + w.bend_azimuth_rad, 2.0 * kPi);
  if (u < 0.0) u += 2.0 * kPi;
  return {w.outer_radius_mm * u, ElbowOffset(w, p),
          w.outer_radius_mm - p.distance_mm};
}

std::optional<double> ElbowRayToSurface(const ElbowWall& w, const Vector3d& p,
                                        const Vector3d& u, bool inner) {
  const double target = inner ? w.inner_radius_mm : w.outer_radius_mm;
  const double wall = w.outer_radius_mm - w.inner_radius_mm;
  const double h = std::max(0.05, wall / 16.0);
  const double l_max = 3.0 * w.outer_radius_mm + 4.0 * wall;
  const Axes ax = AxesOf(w);
  auto g = [&](double l) {
    const Vector3d x = p + l * u;
    return (x - CentreFoot(w, ax, x)).norm() - target;
  };
  auto slope = [&](double l) {
    const Vector3d x = p + l * u;
    const Vector3d r = x - CentreFoot(w, ax, x);
    const double n = r.norm();
    return n > 0.0 ? r.dot(u) / n : 0.0;
  };
  // The crossing in [lo, hi] where g changes sign: Newton kept inside the
  // bracket, bisection when it leaves it.
  auto refine = [&](double lo, double hi) {
    double g_lo = g(lo);
    double l = 0.5 * (lo + hi);
    for (int it = 0; it < 100 && hi - lo > kEps; ++it) {
      const double gl = g(l);
      if (gl == 0.0) return l;
      if ((gl > 0.0) == (g_lo > 0.0)) {
        lo = l;
        g_lo = gl;
      } else {
        hi = l;
      }
      const double d = slope(l);
      double next = d != 0.0 ? l - gl / d : lo - 1.0;
      if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
      if (std::abs(next - l) < 0.1 * kEps) return next;
      l = next;
    }
    return 0.5 * (lo + hi);
  };
  double l0 = kEps, g0 = g(l0);
  const bool from_above = g0 > 0.0;  // outside the target's radius
  if (g0 == 0.0) return std::nullopt;
  double l_prev = l0, g_prev = g0;  // the sample before l0
  for (double l1 = l0 + h;; l1 += h) {
    l1 = std::min(l1, l_max);
    const double g1 = g(l1);
    if ((g1 > 0.0) != from_above || g1 == 0.0) {
      return refine(l0, l1);
    }
    if (inner) {
      if (g1 > wall + kEps) return std::nullopt;  // out through the outer
      // A minimum of ρ between l_prev and l1: does it dip below the target?
      if (from_above && g1 > g0 && g0 < g_prev) {
        double lo = l_prev, hi = l1;
        constexpr double kGolden = 0.6180339887498949;
        double c = hi - kGolden * (hi - lo), d = lo + kGolden * (hi - lo);
        double gc = g(c), gd = g(d);
        for (int it = 0; it < 60 && hi - lo > kEps; ++it) {
          if (gc < gd) {
            hi = d;
            d = c;
            gd = gc;
            c = hi - kGolden * (hi - lo);
            gc = g(c);
          } else {
            lo = c;
            c = d;
            gc = gd;
            d = lo + kGolden * (hi - lo);
            gd = g(d);
          }
        }
        const double l_min = 0.5 * (lo + hi);
        if (g(l_min) <= 0.0) return refine(l_prev, l_min);
      }
    }
    if (l1 >= l_max) return std::nullopt;
    l_prev = l0;
    g_prev = g0;
    l0 = l1;
    g0 = g1;
  }
}

}  // namespace utcell::welds
