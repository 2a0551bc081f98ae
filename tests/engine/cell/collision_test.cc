#include "engine/cell/collision.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

namespace utcell::cell {
namespace {

// Brute force: the minimum over a fine sampling of both segments.
double BruteSegSeg(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1,
                   const Eigen::Vector3d& q0, const Eigen::Vector3d& q1) {
  double best = 1e300;
  const int n = 400;
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector3d p = p0 + (p1 - p0) * (double(i) / n);
    // For a fixed p the nearest point on q is a clamped projection.
    const Eigen::Vector3d d = q1 - q0;
    const double t =
        d.squaredNorm() > 0
            ? std::clamp((p - q0).dot(d) / d.squaredNorm(), 0.0, 1.0)
            : 0.0;
    best = std::min(best, (p - (q0 + t * d)).norm());
  }
  return best;
}

TEST(SegmentSegmentDistance, KnownCases) {
  const Eigen::Vector3d o(0, 0, 0), x(1, 0, 0);
  // Crossing at right angles, 2 apart in z.
  EXPECT_NEAR(
      SegmentSegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 2}, {0, 1, 2}), 2.0,
      1e-12);
  // Parallel, overlapping: the gap.
  EXPECT_NEAR(SegmentSegmentDistance(o, x, {0.5, 3, 0}, {2, 3, 0}), 3.0, 1e-12);
  // Parallel, disjoint along the axis: endpoint to endpoint.
  EXPECT_NEAR(SegmentSegmentDistance(o, x, {4, 4, 0}, {6, 4, 0}), 5.0, 1e-12);
  // Degenerate segments (points).
  EXPECT_NEAR(SegmentSegmentDistance(o, o, {3, 4, 0}, {3, 4, 0}), 5.0, 1e-12);
  EXPECT_NEAR(SegmentSegmentDistance(o, o, {-1, 2, 0}, {1, 2, 0}), 2.0, 1e-12);
}

TEST(SegmentSegmentDistance, MatchesBruteForceOnRandomSegments) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-100, 100);
  auto pt = [&] { return Eigen::Vector3d(u(rng), u(rng), u(rng)); };
  for (int k = 0; k < 300; ++k) {
    const Eigen::Vector3d p0 = pt(), p1 = pt(), q0 = pt(), q1 = pt();
    const double d = SegmentSegmentDistance(p0, p1, q0, q1);
    const double b = BruteSegSeg(p0, p1, q0, q1);
    EXPECT_LE(d, b + 1e-9);
    EXPECT_NEAR(d, b, 0.5) << k;  // sampling step 0.5 mm along ≤ 350 mm
  }
}

TEST(PointAabbSignedDistance, InsideOutsideAndCorner) {
  Aabb box{{0, 0, 0}, {10, 20, 30}};
  EXPECT_NEAR(PointAabbSignedDistance({5, 10, 15}, box), -5.0, 1e-12);
  EXPECT_NEAR(PointAabbSignedDistance({5, 10, 32}, box), 2.0, 1e-12);
  EXPECT_NEAR(PointAabbSignedDistance({13, 24, 15}, box), 5.0, 1e-12);
  EXPECT_NEAR(PointAabbSignedDistance({5, 1, 15}, box), -1.0, 1e-12);
}

TEST(CapsuleAabbClearance, MatchesSampling) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-200, 200);
  const Aabb box{{-50, -30, -20}, {50, 30, 20}};
  for (int k = 0; k < 300; ++k) {
    Capsule c{{u(rng), u(rng), u(rng)}, {u(rng), u(rng), u(rng)}, 10.0};
    double brute = 1e300;
    for (int i = 0; i <= 2000; ++i) {
      brute = std::min(brute, PointAabbSignedDistance(
                                  c.a + (c.b - c.a) * (i / 2000.0), box));
    }
    brute -= c.radius_mm;
    const double d = CapsuleAabbClearance(c, box);
    EXPECT_NEAR(d, brute, 0.35) << k;
    EXPECT_LE(CapsuleAabbLowerBound(c, box), d + 1e-9);
  }
}

TEST(CapsuleCapsuleClearance, SubtractsRadiiAndBoundHolds) {
  Capsule a{{0, 0, 0}, {100, 0, 0}, 10};
  Capsule b{{50, 50, -40}, {50, 50, 40}, 15};
  EXPECT_NEAR(CapsuleCapsuleClearance(a, b), 25.0, 1e-12);
  EXPECT_LE(CapsuleCapsuleLowerBound(a, b), 25.0);
  Capsule c{{50, 20, -40}, {50, 20, 40}, 15};
  EXPECT_NEAR(CapsuleCapsuleClearance(a, c), -5.0, 1e-12);
}

TEST(TubeShell, PointDistances) {
  TubeShell t{100, 125, 1500, true, 25};
  EXPECT_NEAR(PointTubeSignedDistance({200, 0, 700}, t), 75.0, 1e-12);
  EXPECT_NEAR(PointTubeSignedDistance({40, 0, 700}, t), 60.0, 1e-12);  // bore
  EXPECT_NEAR(PointTubeSignedDistance({0, 112.5, 700}, t), -12.5, 1e-12);
  EXPECT_NEAR(PointTubeSignedDistance({0, 0, 1600}, t),
              std::hypot(100.0, 100.0),
              1e-9);  // beyond the open end: to the rim
  EXPECT_NEAR(PointTubeSignedDistance({0, 0, 125}, t), 100.0, 1e-12);  // cap
  EXPECT_NEAR(PointTubeSignedDistance({0, 0, -10}, t), 10.0, 1e-12);
  EXPECT_NEAR(PointTubeSignedDistance({0, 0, 10}, t), -10.0, 1e-12);
  TubeShell open{100, 125, 1500, false, 25};
  EXPECT_NEAR(PointTubeSignedDistance({0, 0, 10}, open), 100.0, 1e-9);
}

// The least of PointTubeSignedDistance at n + 1 evenly spaced points, then
// refined at spacing / 1000 around the best few: within 1e-3 of the spacing
// (the distance is 1-Lipschitz) of the true minimum, and never below it.
double DenseMinimum(const Capsule& c, const TubeShell& t, int n) {
  const Eigen::Vector3d d = c.b - c.a;
  std::vector<std::pair<double, int>> v;
  for (int i = 0; i <= n; ++i)
    v.emplace_back(PointTubeSignedDistance(c.a + d * (i / double(n)), t), i);
  std::sort(v.begin(), v.end());
  double best = v.front().first;
  for (std::size_t k = 0; k < std::min<std::size_t>(v.size(), 8); ++k) {
    for (int j = -1000; j <= 1000; ++j) {
      const double s = (v[k].second + j / 1000.0) / n;
      if (s < 0.0 || s > 1.0) continue;
      best = std::min(best, PointTubeSignedDistance(c.a + d * s, t));
    }
  }
  return best - c.radius_mm;
}

// Random capsules around open and closed tubes, through the bore, the wall,
// past the rims and the cap: the clearance is never above a value the
// distance takes on the segment, and never below the dense minimum by more
// than the dense search's own error.
TEST(TubeShell, CapsuleClearanceIsTheMinimumAlongTheSegment) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-300, 300), z(-200, 1700),
      radius(0, 30);
  const TubeShell closed{100, 125, 1500, true, 25};
  const TubeShell open{100, 125, 1500, false, 25};
  int inside = 0;
  for (int k = 0; k < 800; ++k) {
    const TubeShell& t = (k / 4) % 2 ? closed : open;
    Capsule c{{u(rng), u(rng), z(rng)}, {u(rng), u(rng), z(rng)}, radius(rng)};
    // A quarter of them short; a quarter near a rim of either end (inner or
    // outer), where the distance is to a circle.
    if (k % 4 == 0) c.b = c.a + 0.05 * (c.b - c.a);
    if (k % 4 == 1) {
      const double phi = u(rng) / 300.0 * 3.14159265358979;
      const double r = (k / 8) % 2 ? t.inner_radius_mm : t.outer_radius_mm;
      const double zr = (k / 16) % 2 ? t.length_mm : 0.0;
      const Eigen::Vector3d rim(r * std::cos(phi), r * std::sin(phi), zr);
      const Eigen::Vector3d dir =
          Eigen::Vector3d(u(rng), u(rng), u(rng)).normalized();
      const Eigen::Vector3d off =
          Eigen::Vector3d(u(rng), u(rng), u(rng)) / 30.0;  // within ~17 mm
      const double half = 2.5 + std::abs(u(rng)) / 10.0;   // 2.5..32.5 mm
      c.a = rim + off - half * dir;
      c.b = rim + off + half * dir;
    }
    const double length = (c.b - c.a).norm();
    const double dense = DenseMinimum(c, t, 2000);
    const double exact = CapsuleTubeClearance(c, t);
    EXPECT_LE(exact, dense + 1e-9) << k;
    EXPECT_GE(exact, dense - 1e-3 * length / 2000 - 1e-9) << k;
    inside += exact + c.radius_mm < 0.0;
  }
  EXPECT_GT(inside, 20);  // the wall and the cap are crossed, not only missed
}

// A segment that comes in past the open end's inner rim at 0.5 mm, 3.7 mm
// from the nearest of its samples 10 mm apart, and ends 2 mm from the far
// side of the bore: the clearance is the 0.5 mm at the rim. The previous
// implementation sampled every 10 mm and refined around the best sample,
// which here is the end 2 mm from the wall, and so reported 2.0 mm.
TEST(TubeShell, ANarrowApproachToTheRimIsNotMissed) {
  const TubeShell t{100, 125, 1500, false, 25};
  // The rim's corner at (r, z) = (100, 1500) on the x axis; the point 0.5 mm
  // from it on the bisector into the bore's end, and a direction
  // perpendicular to that bisector, down into the bore.
  const Eigen::Vector3d rim(100, 0, 1500);
  const Eigen::Vector3d closest =
      rim + 0.5 * Eigen::Vector3d(-1, 0, 1).normalized();
  const Eigen::Vector3d down = Eigen::Vector3d(-1, 0, -1).normalized();
  // From 23.7 mm before that point to where x = −98.
  const double to_end = (closest.x() + 98.0) * std::sqrt(2.0);
  const Capsule c{closest - 23.7 * down, closest + to_end * down, 0.0};
  EXPECT_NEAR(PointTubeSignedDistance(c.b, t), 2.0, 1e-9);
  EXPECT_NEAR(CapsuleTubeClearance(c, t), 0.5, 1e-9);
  EXPECT_NEAR(DenseMinimum(c, t, 4000), 0.5, 1e-6);
  // With a radius and turned out of that plane, still the dense minimum.
  for (int k = 1; k <= 20; ++k) {
    const double angle = 0.03 * k;
    const Eigen::Vector3d turned =
        (std::cos(angle) * down + std::sin(angle) * Eigen::Vector3d::UnitY())
            .normalized();
    const Capsule d{closest - 23.7 * turned, closest + 150.0 * turned, 3.0};
    EXPECT_NEAR(CapsuleTubeClearance(d, t), DenseMinimum(d, t, 4000), 1e-6)
        << k;
  }
}

// Cases a review of the exact search found (each failed before its fix).
// A wall of zero thickness: the inner rim's corner was mistaken for the
// outer one and never searched (15.03 mm reported for 13.94).
TEST(TubeShell, ClearanceOfAZeroThicknessWallSearchesBothRims) {
  const TubeShell t{125, 125, 1500, false, 0};
  const Capsule c{{110, 0, 1501}, {124, 0, 1530}, 0.0};
  EXPECT_NEAR(CapsuleTubeClearance(c, t), DenseMinimum(c, t, 20000), 1e-6);
  EXPECT_NEAR(CapsuleTubeClearance(c, t), 13.943023611299853, 1e-6);
}

// A 100 m chord through the wall: rounding in the crossings grew with the
// length and hid the inside of the wall (+1.6e-9 reported for −12.5).
TEST(TubeShell, ALongChordThroughTheWallIsInside) {
  const TubeShell t{100, 125, 1500, false, 0};
  const Capsule c{
      {23664.947156735427, 56536.622907681493, 852.48642015198493},
      {-14924.503634269868, -35717.668524471315, 852.48642015198493},
      0.0};
  EXPECT_NEAR(CapsuleTubeClearance(c, t), -12.5, 1e-6);
}

// Segments that graze the outer rim almost along its tangent: the squared
// quartic is nearly flat there and its roots were off by 1e-4 in t (2.5e-4
// mm reported for 1.8e-4 over 1 m, 3.5e-3 for 2.5e-3 over 4 m).
TEST(TubeShell, AGrazingApproachToARimIsExact) {
  const TubeShell t{100, 125, 1500, false, 0};
  const Capsule one_metre{
      {124.99464609701045, -852.61210267659817, 1501.3903630617367},
      {125.00095925423751, 149.76103256852764, 1499.7562569349698},
      0.0};
  const Capsule four_metres{
      {125.05353486679662, -3148.0510658810776, 1519.5333507255332},
      {124.98606086336245, 842.39679066762938, 1494.7801337030248},
      0.0};
  for (const Capsule& c : {one_metre, four_metres}) {
    const double dense = DenseMinimum(c, t, 400000);
    EXPECT_LE(CapsuleTubeClearance(c, t), dense + 1e-9);
    EXPECT_NEAR(CapsuleTubeClearance(c, t), dense, 2e-6);
  }
  EXPECT_NEAR(CapsuleTubeClearance(one_metre, t), 1.8259e-4, 1e-6);
  EXPECT_NEAR(CapsuleTubeClearance(four_metres, t), 2.5407e-3, 1e-6);
}

TEST(TubeShell, LowerBoundNeverExceedsTheClearance) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-400, 400), z(-300, 1800),
      radius(0, 60);
  const TubeShell closed{100, 125, 1500, true, 25};
  const TubeShell open{100, 125, 1500, false, 25};
  int tight = 0;
  for (int k = 0; k < 500; ++k) {
    const TubeShell& t = k % 2 ? closed : open;
    const Eigen::Vector3d a(u(rng), u(rng), z(rng));
    // Short and long segments: the bound is tight for short ones.
    const double scale = k % 3 == 0 ? 0.02 : 1.0;
    const Eigen::Vector3d b =
        a + scale * Eigen::Vector3d(u(rng), u(rng), z(rng));
    const Capsule c{a, b, radius(rng)};
    double brute = 1e300;
    for (int i = 0; i <= 4000; ++i) {
      brute = std::min(
          brute, PointTubeSignedDistance(c.a + (c.b - c.a) * (i / 4000.0), t));
    }
    brute -= c.radius_mm;
    const double bound = CapsuleTubeLowerBound(c, t);
    EXPECT_LE(bound, brute + 1e-9) << k;
    if (brute - bound < 0.5 * (c.b - c.a).norm() + 1e-9) ++tight;
  }
  // Not vacuous: the bound is within half a segment length every time.
  EXPECT_EQ(tight, 500);
}

// The bound stays below the clearance CapsuleTubeClearance computes (not
// only a dense sampling's) for segments all inside the bore's radius, all
// outside the tube and anywhere, near and far from the walls and the cap;
// and it is the clearance within a micrometre for a bar in the bore.
TEST(TubeShell, LowerBoundStaysBelowTheComputedClearance) {
  std::mt19937 rng(6);
  std::uniform_real_distribution<double> angle(-3.2, 3.2), unit(0, 1),
      z(-300, 1800), radius(0, 40);
  const TubeShell closed{100, 125, 1500, true, 25};
  const TubeShell open{100, 125, 1500, false, 25};
  int inside = 0, outside = 0;
  for (int k = 0; k < 20000; ++k) {
    const TubeShell& t = k % 2 ? closed : open;
    // Ends at radii within the bore, beyond the tube, or anywhere.
    const int kind = k % 3;
    const auto end = [&] {
      const double r = kind == 0   ? 100 * std::sqrt(unit(rng))
                       : kind == 1 ? 125 + 300 * unit(rng)
                                   : 400 * unit(rng);
      const double a = angle(rng);
      return Eigen::Vector3d(r * std::cos(a), r * std::sin(a), z(rng));
    };
    const Capsule c{end(), end(), radius(rng)};
    const double bound = CapsuleTubeLowerBound(c, t);
    const double clearance = CapsuleTubeClearance(c, t);
    ASSERT_LE(bound, clearance) << k;
    const double centred = PointTubeSignedDistance(0.5 * (c.a + c.b), t) -
                           0.5 * (c.b - c.a).norm() - c.radius_mm;
    if (bound > centred) (kind == 0 ? inside : outside)++;
  }
  // Not vacuous: the radial bounds beat the centre's, inside and outside.
  EXPECT_GT(inside, 1000);
  EXPECT_GT(outside, 1000);
  const Capsule bar{{44, 0, 1200}, {44, 0, 1900}, 20};
  EXPECT_NEAR(CapsuleTubeLowerBound(bar, closed), 36.0, 1e-5);
  EXPECT_LE(CapsuleTubeLowerBound(bar, closed),
            CapsuleTubeClearance(bar, closed));
}

TEST(TubeShell, BarInsideTheBoreKeepsItsGap) {
  const TubeShell t{100, 125, 1500, true, 25};
  // A bar along the axis, 44 mm off it, radius 20: 36 mm from the bore.
  Capsule bar{{44, 0, 1200}, {44, 0, 1900}, 20};
  EXPECT_NEAR(CapsuleTubeClearance(bar, t), 36.0, 1e-6);
}

}  // namespace
}  // namespace utcell::cell
