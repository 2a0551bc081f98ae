#include "engine/welds/elbow_wall.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "engine/core/errors.h"
#include "engine/welds/weld_echoes.h"
#include "engine/welds/weld_part.h"

namespace utcell::welds {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

using Eigen::Vector3d;
using ultrasound::AngleBeam;
using ultrasound::AngleBeamProbe;
using ultrasound::Solid;

// r 100, wall 12, R_b 300, weld plane z = 0, bending towards +x.
Wall ElbowTestWall(double bend_radius_mm = 300.0) {
  Wall w;
  w.elbow = true;
  w.elbow_wall = ElbowWallOf(ElbowWeld{100.0, bend_radius_mm, 0.0, 0.0}, 12.0);
  w.thickness_mm = 12.0;
  return w;
}

// The bend plane (α = 0 or π) is the torus' plane of symmetry: its surfaces
// cut it in circles about the bend centre C = (R_b, 0, 0), of radius
// R_b + r at the extrados and R_b − r at the intrados. A ray in that plane
// meets them as the pipe's triangle formula says.
TEST(ElbowWallTest, ExtradosLegsAgainstTheBendCircles) {
  const Wall wall = ElbowTestWall();
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  const Vector3d c(300, 0, 0);
  const double t0 = 40 * kDeg, theta = 45 * kDeg;
  const Vector3d nt(std::cos(t0), 0, -std::sin(t0));     // towards C
  const Vector3d back(-std::sin(t0), 0, -std::cos(t0));  // towards the weld
  const Vector3d exit = c - 400.0 * nt;
  const Vector3d dir = std::cos(theta) * nt + std::sin(theta) * back;
  const BeamPath path = TraceBeam(wall, beam, exit, dir, 2);
  ASSERT_EQ(path.legs, 2);
  const double big = 400.0, small = 388.0;
  EXPECT_NEAR(path.leg[0].length_mm,
              big * std::cos(theta) -
                  std::sqrt(small * small -
                            big * big * std::sin(theta) * std::sin(theta)),
              1e-8);
  const double phi = std::asin(big * std::sin(theta) / small);
  EXPECT_NEAR(path.leg[0].end_incidence_rad, phi, 1e-8);
  const Vector3d hit = path.leg[1].start;
  EXPECT_NEAR((hit - c).norm(), small, 1e-8);
  // The inner surface's normal into the wall points away from C.
  EXPECT_NEAR((path.leg[0].end_normal - (hit - c).normalized()).norm(), 0.0,
              1e-9);
  EXPECT_NEAR(
      path.leg[1].length_mm,
      std::sqrt(big * big - small * small * std::sin(phi) * std::sin(phi)) -
          small * std::cos(phi),
      1e-8);
  // In the plane: the reflection keeps y = 0.
  EXPECT_NEAR(path.leg[1].dir.y(), 0.0, 1e-12);
}

TEST(ElbowWallTest, IntradosLegsAgainstTheBendCircles) {
  // At the intrados the outer surface is the circle of R_b − r = 200 and the
  // inner one of 212: from the outer the beam goes away from C.
  const Wall wall = ElbowTestWall();
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  const Vector3d c(300, 0, 0);
  const double t0 = 40 * kDeg, theta = 60 * kDeg;
  const Vector3d out(-std::cos(t0), 0, std::sin(t0));  // away from C
  const Vector3d back(-std::sin(t0), 0, -std::cos(t0));
  const Vector3d exit = c + 200.0 * out;
  const Vector3d dir = std::cos(theta) * out + std::sin(theta) * back;
  const BeamPath path = TraceBeam(wall, beam, exit, dir, 2);
  ASSERT_EQ(path.legs, 2);
  const double a = 200.0, b = 212.0;
  const double s = std::sin(theta);
  EXPECT_NEAR(path.leg[0].length_mm,
              std::sqrt(b * b - a * a * s * s) - a * std::cos(theta), 1e-8);
  const double phi = std::asin(a * s / b);
  EXPECT_NEAR(path.leg[0].end_incidence_rad, phi, 1e-8);
  EXPECT_NEAR((path.leg[1].start - c).norm(), b, 1e-8);
  const double sp = std::sin(phi);
  EXPECT_NEAR(path.leg[1].length_mm,
              b * std::cos(phi) - std::sqrt(a * a - b * b * sp * sp), 1e-8);
  EXPECT_NEAR(
      (path.leg[1].start + path.leg[1].length_mm * path.leg[1].dir - c).norm(),
      a, 1e-8);
}

TEST(ElbowWallTest, AGrazingRayCrossesTheBoreOnlyWhenItDipsIntoIt) {
  // At the extrados a ray whose closest approach to C is 387.9 mm cuts the
  // inner circle (388) in a chord of 2·√(388² − 387.9²) = 17.6 mm, shorter
  // than the sampling would see unaided at some angles; at 388.1 it misses.
  const Wall wall = ElbowTestWall();
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  const Vector3d c(300, 0, 0);
  const double t0 = 60 * kDeg;
  const Vector3d nt(std::cos(t0), 0, -std::sin(t0));
  const Vector3d back(-std::sin(t0), 0, -std::cos(t0));
  const Vector3d exit = c - 400.0 * nt;
  for (const double closest : {387.9, 387.99, 388.1}) {
    const double theta = std::asin(closest / 400.0);
    const Vector3d dir = std::cos(theta) * nt + std::sin(theta) * back;
    const std::optional<double> l =
        ElbowRayToSurface(wall.elbow_wall, exit, dir, true);
    if (closest < 388.0) {
      ASSERT_TRUE(l.has_value()) << closest;
      EXPECT_NEAR(*l,
                  400.0 * std::cos(theta) -
                      std::sqrt(388.0 * 388.0 - closest * closest),
                  1e-7)
          << closest;
    } else {
      EXPECT_FALSE(l.has_value()) << closest;
    }
  }
}

// With a bend radius of 10 km the torus is, over a beam's legs, the pipe's
// cylinder (the tube's axis strays (50 mm)²/(2 R_b) = 0.13 µm from z_B and
// tilts by 50 mm / R_b = 5 µrad): a skewed beam off the bend plane, from the
// torus across the weld plane onto the straight pipe, traced on the torus
// and on the cylinder.
TEST(ElbowWallTest, ALargeBendRadiusTendsToTheCylinder) {
  const Wall torus = ElbowTestWall(1e7);
  Wall cylinder;
  cylinder.cylinder = {Vector3d::Zero(), Vector3d::UnitZ(), 100.0, 88.0};
  cylinder.thickness_mm = 12.0;
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  const WeldPart part{ElbowWeld{100.0, 1e7, 0.0, 0.0}, 12.0,
                      *FindWallMaterial("steel")};
  const WeldGeometry g(part);
  for (const double y : {30.0, 5.0}) {
    const WeldFrame f = g.Frame(200.0, y);
    const double skew = 20 * kDeg, theta = 60 * kDeg;
    const Vector3d across =
        -std::cos(skew) * f.offset_dir + std::sin(skew) * f.along;
    const Vector3d dir = std::cos(theta) * f.normal + std::sin(theta) * across;
    const BeamPath a = TraceBeam(torus, beam, f.p, dir, 4);
    const BeamPath b = TraceBeam(cylinder, beam, f.p, dir, 4);
    ASSERT_EQ(a.legs, 4);
    ASSERT_EQ(b.legs, 4);
    for (int k = 0; k < 4; ++k) {
      EXPECT_NEAR(a.leg[k].length_mm, b.leg[k].length_mm, 1e-3) << k;
      EXPECT_NEAR(a.leg[k].end_incidence_rad, b.leg[k].end_incidence_rad, 2e-5)
          << k;
      EXPECT_NEAR((a.leg[k].dir - b.leg[k].dir).norm(), 0.0, 2e-5) << k;
    }
  }
}

TEST(ElbowWallTest, OnTheStraightPipeItIsTheCylinder) {
  // A beam from y = −5 running down the straight pipe, away from the weld
  // plane: the same legs as the cylinder's to rounding.
  const Wall torus = ElbowTestWall();
  Wall cylinder;
  cylinder.cylinder = {Vector3d::Zero(), Vector3d::UnitZ(), 100.0, 88.0};
  cylinder.thickness_mm = 12.0;
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  const double theta = 45 * kDeg, az = 130 * kDeg;
  const Vector3d radial(std::cos(az), std::sin(az), 0.0);
  const Vector3d exit = 100.0 * radial + Vector3d(0, 0, -5);
  const Vector3d dir =
      -std::cos(theta) * radial - std::sin(theta) * Vector3d::UnitZ();
  const BeamPath a = TraceBeam(torus, beam, exit, dir, 2);
  const BeamPath b = TraceBeam(cylinder, beam, exit, dir, 2);
  ASSERT_EQ(a.legs, 2);
  ASSERT_EQ(b.legs, 2);
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(a.leg[k].length_mm, b.leg[k].length_mm, 1e-8);
    EXPECT_NEAR((a.leg[k].end_normal - b.leg[k].end_normal).norm(), 0.0, 1e-9);
  }
}

TEST(ElbowWallTest, WeldCoordinatesInvertThePartsPoints) {
  const WeldPart part{ElbowWeld{100.0, 300.0, 20.0, 30 * kDeg}, 12.0,
                      *FindWallMaterial("steel")};
  const WeldGeometry g(part);
  ASSERT_TRUE(g.elbow());
  EXPECT_NEAR(g.weld_length_mm(), 200.0 * kPi, 1e-9);
  for (const double s : {0.5, 100.0, 250.0, 400.0, 600.0}) {
    for (const double y : {-30.0, -2.0, 0.0, 3.0, 40.0, 250.0}) {
      for (const double d : {0.0, 5.0, 12.0}) {
        const Vector3d p = g.Point(s, y, d);
        const Vector3d w = ElbowWeldCoordinates(g.elbow_wall(), p);
        EXPECT_NEAR(w.x(), s, 1e-9) << s << " " << y << " " << d;
        EXPECT_NEAR(w.y(), y, 1e-9) << s << " " << y << " " << d;
        EXPECT_NEAR(w.z(), d, 1e-9) << s << " " << y << " " << d;
      }
      // The frame's normal is the surface's: towards the centre line.
      const WeldFrame f = g.Frame(s, y);
      const ElbowPoint e = LocateInElbow(g.elbow_wall(), f.p);
      EXPECT_NEAR((f.normal + e.radial).norm(), 0.0, 1e-9);
      EXPECT_NEAR(f.offset_dir.dot(f.normal), 0.0, 1e-9);
    }
  }
  // The outlet beyond the 90° bend: 20 mm past it along e_b.
  const ElbowWall& w = g.elbow_wall();
  const Vector3d eb(std::cos(30 * kDeg), std::sin(30 * kDeg), 0.0);
  const Vector3d p = w.bend_radius_mm * eb + Vector3d(0, 0, 20.0 + 300.0) +
                     20.0 * eb + Vector3d(0, 0, 95.0);
  const ElbowPoint e = LocateInElbow(w, p);
  EXPECT_EQ(e.piece, 2);
  EXPECT_NEAR(e.distance_mm, 95.0, 1e-9);
  EXPECT_NEAR(std::cos(e.alpha_rad), -1.0, 1e-12);  // the extrados
  EXPECT_NEAR(ElbowOffset(w, e), 400.0 * kPi / 2 + 20.0, 1e-9);
}

TEST(ElbowWallTest, DefectsOutsideTheElbowsWallAreRefusedAtTheirField) {
  WeldPart part{ElbowWeld{100.0, 300.0, 0.0, 0.0}, 12.0,
                *FindWallMaterial("steel")};
  part.defects = {{"ok", 100.0, 6.0, 6.0, SideDrilledHole{1.0, 10.0}}};
  EXPECT_NO_THROW(ValidateDefects(WeldGeometry(part)));
  part.defects = {{"deep", 100.0, 6.0, 11.8, SideDrilledHole{1.0, 10.0}}};
  try {
    ValidateDefects(WeldGeometry(part));
    ADD_FAILURE() << "a hole through the inner surface was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "part.defects[0].d_mm");
  }
  // Beyond the 90° bend on its inner side, (300 − 100)·π/2 = 314 mm.
  part.defects = {{"far", 100.0, 320.0, 6.0, SideDrilledHole{1.0, 10.0}}};
  try {
    ValidateDefects(WeldGeometry(part));
    ADD_FAILURE() << "a hole beyond the elbow was accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "part.defects[0].y_mm");
  }
}

}  // namespace
}  // namespace utcell::welds
