#include "engine/cell/collision.h"

#include <algorithm>
#include <cmath>

namespace utcell::cell {
namespace {

constexpr double kGolden = 0.6180339887498949;

// Minimises a function that is convex on [lo, hi] by golden section.
template <typename F>
double GoldenMin(F&& f, double lo, double hi, int iterations) {
  double x1 = hi - kGolden * (hi - lo);
  double x2 = lo + kGolden * (hi - lo);
  double f1 = f(x1);
  double f2 = f(x2);
  for (int i = 0; i < iterations; ++i) {
    if (f1 <= f2) {
      hi = x2;
      x2 = x1;
      f2 = f1;
      x1 = hi - kGolden * (hi - lo);
      f1 = f(x1);
    } else {
      lo = x1;
      x1 = x2;
      f1 = f2;
      x2 = lo + kGolden * (hi - lo);
      f2 = f(x2);
    }
  }
  return std::min({f1, f2, f(lo), f(hi)});
}

// Signed distance to the rectangle [r0, r1] × [z0, z1] of the (r, z) plane.
// Cell coordinates are millimetres (|x| < 1e6), far from where x² over- or
// underflows, so sqrt(x² + y²) replaces std::hypot, whose exact rounding
// costs several times more in this innermost loop.
double RectSignedDistance(double r, double z, double r0, double r1, double z0,
                          double z1) {
  const double dr = std::max(r0 - r, r - r1);
  const double dz = std::max(z0 - z, z - z1);
  const double pr = std::max(dr, 0.0);
  const double pz = std::max(dz, 0.0);
  return std::sqrt(pr * pr + pz * pz) + std::min(std::max(dr, dz), 0.0);
}

}  // namespace

double SegmentSegmentDistance(const Eigen::Vector3d& p0,
                              const Eigen::Vector3d& p1,
                              const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1) {
  const Eigen::Vector3d d1 = p1 - p0;
  const Eigen::Vector3d d2 = q1 - q0;
  const Eigen::Vector3d r = p0 - q0;
  const double a = d1.squaredNorm();
  const double e = d2.squaredNorm();
  const double f = d2.dot(r);
  constexpr double kEps = 1e-18;
  double s = 0;
  double t = 0;
  if (a <= kEps && e <= kEps) return r.norm();
  if (a <= kEps) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kEps) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      // Parallel segments: any s works, take 0 and fix t below.
      s = denom > kEps * a * e ? std::clamp((b * f - c * e) / denom, 0.0, 1.0)
                               : 0.0;
      t = (b * s + f) / e;
      if (t < 0) {
        t = 0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1) {
        t = 1;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return ((p0 + s * d1) - (q0 + t * d2)).norm();
}

double PointAabbSignedDistance(const Eigen::Vector3d& p, const Aabb& box) {
  const Eigen::Vector3d d = (box.lo - p).cwiseMax(p - box.hi);
  return d.cwiseMax(0.0).norm() + std::min(d.maxCoeff(), 0.0);
}

double PointTubeSignedDistance(const Eigen::Vector3d& p,
                               const TubeShell& tube) {
  const double r = std::sqrt(p.x() * p.x() + p.y() * p.y());
  double d = RectSignedDistance(r, p.z(), tube.inner_radius_mm,
                                tube.outer_radius_mm, 0.0, tube.length_mm);
  if (tube.closed_at_z0) {
    // The cap's rectangle starts at r = −outer so that the axis is inside it.
    d = std::min(d, RectSignedDistance(r, p.z(), -tube.outer_radius_mm,
                                       tube.outer_radius_mm, 0.0,
                                       tube.cap_thickness_mm));
  }
  return d;
}

double CapsuleCapsuleClearance(const Capsule& c1, const Capsule& c2) {
  return SegmentSegmentDistance(c1.a, c1.b, c2.a, c2.b) - c1.radius_mm -
         c2.radius_mm;
}

double CapsuleAabbClearance(const Capsule& c, const Aabb& box) {
  const Eigen::Vector3d d = c.b - c.a;
  auto f = [&](double t) { return PointAabbSignedDistance(c.a + t * d, box); };
  return GoldenMin(f, 0.0, 1.0, 30) - c.radius_mm;
}

double CapsuleTubeClearance(const Capsule& c, const TubeShell& tube,
                            double sample_mm) {
  if (!(sample_mm > 0)) sample_mm = 10.0;
  const Eigen::Vector3d d = c.b - c.a;
  const double length = d.norm();
  const int n = std::max(1, static_cast<int>(std::ceil(length / sample_mm)));
  auto f = [&](double t) { return PointTubeSignedDistance(c.a + t * d, tube); };
  int best = 0;
  double best_value = f(0.0);
  for (int i = 1; i <= n; ++i) {
    const double v = f(static_cast<double>(i) / n);
    if (v < best_value) {
      best_value = v;
      best = i;
    }
  }
  const double lo = std::max(0, best - 1) / static_cast<double>(n);
  const double hi = std::min(n, best + 1) / static_cast<double>(n);
  return std::min(best_value, GoldenMin(f, lo, hi, 20)) - c.radius_mm;
}

double CapsuleTubeLowerBound(const Capsule& c, const TubeShell& tube) {
  const Eigen::Vector3d centre = 0.5 * (c.a + c.b);
  const double half = 0.5 * (c.b - c.a).norm();
  return PointTubeSignedDistance(centre, tube) - half - c.radius_mm;
}

double CapsuleAabbLowerBound(const Capsule& c, const Aabb& box) {
  const Eigen::Vector3d centre = 0.5 * (c.a + c.b);
  const double half = 0.5 * (c.b - c.a).norm();
  return PointAabbSignedDistance(centre, box) - half - c.radius_mm;
}

double CapsuleCapsuleLowerBound(const Capsule& c1, const Capsule& c2) {
  const double h1 = 0.5 * (c1.b - c1.a).norm();
  const double h2 = 0.5 * (c2.b - c2.a).norm();
  return (0.5 * (c1.a + c1.b) - 0.5 * (c2.a + c2.b)).norm() - h1 - h2 -
         c1.radius_mm - c2.radius_mm;
}

}  // namespace utcell::cell
