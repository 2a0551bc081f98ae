#include "engine/cell/collision.h"

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <limits>

#include "engine/geometry/segments.h"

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

// Parameters in [lo, hi] (along a segment: [0, 1]) at which its distance to a
// rectangle of the (r, z) half-plane is evaluated. At most 27 + 4 · 10 are
// added (the crossings, the axis, the inside kinks, four corners); more would
// be dropped, which the assertion rules out.
struct Candidates {
  explicit Candidates(double lo_ = 0.0, double hi_ = 1.0) : lo(lo_), hi(hi_) {}
  double lo, hi;
  std::array<double, 96> t;
  int n = 0;
  void Add(double v) {
    if (!(v >= lo && v <= hi)) return;
    assert(n < static_cast<int>(t.size()));
    if (n < static_cast<int>(t.size())) t[n++] = v;
  }
};

// p[0] + p[1] x + ... + p[deg] x^deg by Horner's rule.
double Polynomial(const double* p, int deg, double x) {
  double y = p[deg];
  for (int i = deg - 1; i >= 0; --i) y = y * x + p[i];
  return y;
}

// Adds to `out` every real root in [out->lo, out->hi] of the polynomial p
// (degree <= 4, coefficients from the constant up), and its critical points
// there; up to degree 2 in closed form. Above, the critical points (found the
// same way on the derivative) cut the interval into pieces on which p is
// monotone; a root inside a piece is where p changes sign, found by Newton's
// method kept inside the shrinking bracket (bisection where a step would
// leave it); a root where p only touches zero is a critical point, which is
// added as well. Extra points are harmless: the caller evaluates the distance
// at each.
void AddRoots(const double* p, int deg, Candidates* out) {
  while (deg > 0 && p[deg] == 0.0) --deg;
  if (deg <= 0) return;
  if (deg == 1) {
    out->Add(-p[0] / p[1]);
    return;
  }
  if (deg == 2) {
    // The larger root without cancellation, the other from the product of
    // the roots; the vertex is the critical point.
    out->Add(-p[1] / (2.0 * p[2]));
    const double disc = p[1] * p[1] - 4.0 * p[2] * p[0];
    if (disc < 0.0) return;
    const double h = -0.5 * (p[1] + std::copysign(std::sqrt(disc), p[1]));
    out->Add(h / p[2]);
    if (h != 0.0) out->Add(p[0] / h);
    return;
  }
  double dp[4];
  for (int i = 1; i <= deg; ++i) dp[i - 1] = i * p[i];
  Candidates critical(out->lo, out->hi);
  AddRoots(dp, deg - 1, &critical);
  std::sort(critical.t.begin(), critical.t.begin() + critical.n);
  double a = out->lo;
  double fa = Polynomial(p, deg, a);
  for (int k = 0; k <= critical.n; ++k) {
    const double b = k < critical.n ? critical.t[k] : out->hi;
    const double fb = Polynomial(p, deg, b);
    if (k < critical.n) out->Add(b);
    if (fa == 0.0) out->Add(a);
    if ((fa < 0.0 && fb > 0.0) || (fa > 0.0 && fb < 0.0)) {
      const bool rising = fa < 0.0;
      double x0 = a, x1 = b, x = 0.5 * (a + b);
      for (int it = 0; it < 100; ++it) {
        const double f = Polynomial(p, deg, x);
        if (f == 0.0) break;
        ((f < 0.0) == rising ? x0 : x1) = x;
        double next = x - f / Polynomial(dp, deg - 1, x);
        if (!(next > x0 && next < x1)) next = 0.5 * (x0 + x1);
        const bool done = std::abs(next - x) <= 1e-15 || x1 - x0 <= 1e-15;
        x = next;
        if (done) break;
      }
      out->Add(x);
    }
    a = b;
    fa = fb;
  }
  if (fa == 0.0) out->Add(a);
}

// The exact minimum over t in [0, 1] of RectSignedDistance(r(t), z(t), r0, r1,
// z0, z1) for the point a + t d, r = its distance from the z axis. With
// q(t) = r(t)² (a quadratic) and z(t) (linear), the distance has on each piece
// of the segment one closed form: r0 − r or r − r1 beside a face of the
// rectangle, a linear one beside an end, the distance to a corner beyond both,
// and inside the largest of the four. r0 − r is concave and the end terms
// linear, so the minimum lies at the ends of the segment, where it crosses
// from one piece to another (r = r0, r = r1, z = z0, z = z1), where r is
// least (the only minimum of r − r1), inside where two of the four terms are
// equal (each a quadratic equation in t), or where the distance to a corner
// (rc, zc) is stationary: (r − rc)² + (z − zc)² has a zero derivative where
// r (q' + 2 (z − zc) z') = rc q', which squared is a quartic. Those points
// are found (AddRoots) and the distance is taken at each; a corner's quartic
// only for a corner whose region the segment enters.
double SegmentRectMin(const Eigen::Vector3d& a, const Eigen::Vector3d& d,
                      double r0, double r1, double z0, double z1) {
  // q(t) = q0 + q1 t + q2 t², z(t) = za + zb t.
  const double q0 = a.x() * a.x() + a.y() * a.y();
  const double q1 = 2.0 * (a.x() * d.x() + a.y() * d.y());
  const double q2 = d.x() * d.x() + d.y() * d.y();
  const double za = a.z(), zb = d.z();
  const auto q = [&](double t) { return q0 + t * (q1 + t * q2); };
  Candidates c;
  // Where r(t) = k0 + k1 t (a root where k0 + k1 t < 0 is an extra point).
  const auto r_equals = [&](double k0, double k1) {
    const double p[3] = {q0 - k0 * k0, q1 - 2.0 * k0 * k1, q2 - k1 * k1};
    AddRoots(p, 2, &c);
  };
  const auto z_equals = [&](double value) {
    if (zb != 0.0) c.Add((value - za) / zb);
  };
  // The ends, the crossings from piece to piece, the point nearest the axis.
  c.Add(0.0);
  c.Add(1.0);
  if (r0 > 0.0) r_equals(r0, 0.0);
  r_equals(r1, 0.0);
  z_equals(z0);
  z_equals(z1);
  const double t_axis = q2 > 0.0 ? std::clamp(-q1 / (2.0 * q2), 0.0, 1.0) : 0.0;
  c.Add(t_axis);
  // Inside: two of r0 − r, r − r1, z0 − z, z − z1 equal. (Whether the segment
  // enters the material at all is not decided from the crossings: their
  // rounding grows with the segment's length.)
  r_equals(r0 - z0 + za, zb);   // r0 − r = z0 − z
  r_equals(r0 + z1 - za, -zb);  // r0 − r = z − z1
  r_equals(r1 + z0 - za, -zb);  // r − r1 = z0 − z
  r_equals(r1 - z1 + za, zb);   // r − r1 = z − z1
  if (r0 + r1 > 0.0) r_equals(0.5 * (r0 + r1), 0.0);
  z_equals(0.5 * (z0 + z1));
  // Beyond a corner (rc, zc): z past zc on the outer side, and r past rc
  // (towards the axis at the inner corner r0, outward at the outer one r1)
  // somewhere on that stretch. q is convex: its largest value on the stretch
  // is at an end, its least at the clamped point nearest the axis.
  for (const double zc : {z0, z1}) {
    const double outward = zc == z0 ? -1.0 : 1.0;
    double t_lo = 0.0, t_hi = 1.0;
    if (zb != 0.0) {
      const double t_at = (zc - za) / zb;
      if ((zb > 0.0) == (outward > 0.0)) {
        t_lo = std::max(t_lo, t_at);
      } else {
        t_hi = std::min(t_hi, t_at);
      }
    } else if ((za - zc) * outward <= 0.0) {
      continue;
    }
    if (t_lo > t_hi) continue;
    for (const bool inner : {true, false}) {
      const double rc = inner ? r0 : r1;
      if (rc < 0.0) continue;  // r >= 0 never gets past it
      const bool visited = inner ? q(std::clamp(t_axis, t_lo, t_hi)) < rc * rc
                                 : std::max(q(t_lo), q(t_hi)) > rc * rc;
      if (!visited) continue;
      // The stationary points, in s = t − t_axis (the quartic's coefficients
      // are then far smaller, and its roots better conditioned, than about
      // t = 0): q(s) = Q0 + Q1 s + Q2 s², z − zc = Z0 + zb s, and
      // q (A0 + A1 s)² − rc² (B0 + B1 s)², A = q' + 2 (z − zc) zb, B = q'.
      const double Q0 = q(t_axis), Q1 = q1 + 2.0 * q2 * t_axis, Q2 = q2;
      const double Z0 = za + zb * t_axis - zc;
      const double A0 = Q1 + 2.0 * Z0 * zb;
      const double A1 = 2.0 * Q2 + 2.0 * zb * zb;
      const double B0 = Q1, B1 = 2.0 * Q2;
      const double s0 = A0 * A0, s1 = 2.0 * A0 * A1, s2 = A1 * A1;
      const double w = rc * rc;
      const double p[5] = {Q0 * s0 - w * B0 * B0,
                           Q0 * s1 + Q1 * s0 - w * 2.0 * B0 * B1,
                           Q0 * s2 + Q1 * s1 + Q2 * s0 - w * B1 * B1,
                           Q1 * s2 + Q2 * s1, Q2 * s2};
      Candidates roots(t_lo - t_axis, t_hi - t_axis);
      AddRoots(p, 4, &roots);
      for (int k = 0; k < roots.n; ++k) {
        // Each root, and the same polished by Newton's method on the
        // unsquared condition h(t) = q' (1 − rc / r) + 2 (z − zc) zb = 0,
        // which squaring made flat where the segment grazes the rim.
        double t = roots.t[k] + t_axis;
        c.Add(t);
        for (int it = 0; it < 4; ++it) {
          const double qt = q(t);
          if (!(qt > 0.0)) break;
          const double r = std::sqrt(qt);
          const double dq = q1 + 2.0 * q2 * t;
          const double h = dq * (1.0 - rc / r) + 2.0 * (za + zb * t - zc) * zb;
          const double dh = 2.0 * q2 * (1.0 - rc / r) +
                            dq * dq * rc / (2.0 * qt * r) + 2.0 * zb * zb;
          if (!(dh > 0.0)) break;  // not near a minimum: keep the root
          const double next = t - h / dh;
          if (!(next >= t_lo && next <= t_hi)) break;
          t = next;
        }
        c.Add(t);
      }
    }
  }
  double best = std::numeric_limits<double>::infinity();
  for (int i = 0; i < c.n; ++i) {
    const Eigen::Vector3d x = a + c.t[i] * d;
    const double r = std::sqrt(x.x() * x.x() + x.y() * x.y());
    best = std::min(best, RectSignedDistance(r, x.z(), r0, r1, z0, z1));
  }
  return best;
}

}  // namespace

double SegmentSegmentDistance(const Eigen::Vector3d& p0,
                              const Eigen::Vector3d& p1,
                              const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1) {
  // The same bits as the norm of the closest points' difference: Eigen's
  // norm() is the square root of squaredNorm().
  return std::sqrt(geometry::SegmentSegmentSquaredDistance(p0, p1, q0, q1));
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

double CapsuleTubeClearance(const Capsule& c, const TubeShell& tube) {
  const Eigen::Vector3d d = c.b - c.a;
  double m = SegmentRectMin(c.a, d, tube.inner_radius_mm, tube.outer_radius_mm,
                            0.0, tube.length_mm);
  if (tube.closed_at_z0) {
    // As PointTubeSignedDistance: the cap's rectangle from r = −outer.
    m = std::min(
        m, SegmentRectMin(c.a, d, -tube.outer_radius_mm, tube.outer_radius_mm,
                          0.0, tube.cap_thickness_mm));
  }
  return m - c.radius_mm;
}

double CapsuleTubeLowerBound(const Capsule& c, const TubeShell& tube) {
  const Eigen::Vector3d centre = 0.5 * (c.a + c.b);
  const double half = 0.5 * (c.b - c.a).norm();
  const double centred = PointTubeSignedDistance(centre, tube) - half;
  // RectSignedDistance is at least r0 − r where r ≤ r0 and at least r − r1
  // where r ≥ r1 (that term is then ≥ 0 and the corner's distance is no
  // less), and at least z − z1 above the rectangle, z0 − z below it. Along
  // the segment r² is convex in t: r is largest at an end, least at the
  // point nearest the axis. So a segment all within the bore's radius is at
  // least r0 − max r from the shell (and from the cap, which spans every
  // such r, at least its distance in z); one all beyond the outer radius is
  // at least min r − r1 from both. A bar inside the bore gets its clearance
  // within rounding instead of half its length below. The margin keeps the
  // bound below the clearance CapsuleTubeClearance computes, rounding and
  // all.
  constexpr double kMarginMm = 1e-6;
  double radial = -std::numeric_limits<double>::infinity();
  const double qa = c.a.x() * c.a.x() + c.a.y() * c.a.y();
  const double qb = c.b.x() * c.b.x() + c.b.y() * c.b.y();
  const double r_max = std::sqrt(std::max(qa, qb));
  if (r_max <= tube.inner_radius_mm) {
    radial = tube.inner_radius_mm - r_max;
    if (tube.closed_at_z0) {
      const double z_lo = std::min(c.a.z(), c.b.z());
      const double z_hi = std::max(c.a.z(), c.b.z());
      const double cap =
          z_lo > tube.cap_thickness_mm
              ? z_lo - tube.cap_thickness_mm
              : (z_hi < 0.0 ? -z_hi : -std::numeric_limits<double>::infinity());
      radial = std::min(radial, cap);
    }
  } else {
    const Eigen::Vector3d d = c.b - c.a;
    const double q1 = 2.0 * (c.a.x() * d.x() + c.a.y() * d.y());
    const double q2 = d.x() * d.x() + d.y() * d.y();
    const double t = q2 > 0.0 ? std::clamp(-q1 / (2.0 * q2), 0.0, 1.0) : 0.0;
    const double q = std::min({qa, qb, qa + t * (q1 + t * q2)});
    const double r_min = std::sqrt(std::max(q, 0.0));
    if (r_min >= tube.outer_radius_mm) radial = r_min - tube.outer_radius_mm;
  }
  return std::max(centred, radial - kMarginMm) - c.radius_mm;
}

double CapsuleAabbLowerBound(const Capsule& c, const Aabb& box) {
  const Eigen::Vector3d centre = 0.5 * (c.a + c.b);
  const double half = 0.5 * (c.b - c.a).norm();
  return PointAabbSignedDistance(centre, box) - half - c.radius_mm;
}

CapsuleSphere SphereOf(const Capsule& c) {
  return {0.5 * (c.a + c.b), 0.5 * (c.b - c.a).norm(), c.radius_mm};
}

double CapsuleCapsuleLowerBound(const CapsuleSphere& s1,
                                const CapsuleSphere& s2) {
  return (s1.centre - s2.centre).norm() - s1.half_length_mm -
         s2.half_length_mm - s1.radius_mm - s2.radius_mm;
}

double CapsuleCapsuleLowerBound(const Capsule& c1, const Capsule& c2) {
  return CapsuleCapsuleLowerBound(SphereOf(c1), SphereOf(c2));
}

}  // namespace utcell::cell
