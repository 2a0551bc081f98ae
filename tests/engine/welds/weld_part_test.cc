#include "engine/welds/weld_part.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

constexpr double kPi = 3.14159265358979323846;

WeldPart Circumferential() {
  WeldPart part;
  part.shape = CircumferentialWeld{.radius_mm = 150.0, .z_mm = 40.0};
  part.wall_mm = 12.0;
  part.material = *FindWallMaterial("steel");
  return part;
}

WeldPart Branch() {
  WeldPart part;
  part.shape = BranchWeld{
      .r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0, .gamma_rad = 0.0};
  part.wall_mm = 15.0;
  part.material = *FindWallMaterial("stainless_steel");
  part.bead.cap_width_mm = 24.0;
  return part;
}

double FromAxis(const WallCylinder& w, const Eigen::Vector3d& p) {
  const Eigen::Vector3d q = p - w.axis_point;
  return (q - q.dot(w.axis_dir) * w.axis_dir).norm();
}

std::string FieldOf(const WeldGeometry& g) {
  try {
    ValidateDefects(g);
  } catch (const InvalidArgument& e) {
    return e.field();
  }
  return "";
}

TEST(WeldPartTest, MaterialsAreTheTableValues) {
  const WallMaterial* steel = FindWallMaterial("steel");
  ASSERT_NE(steel, nullptr);
  EXPECT_EQ(steel->longitudinal_m_per_s, 5920.0);
  EXPECT_EQ(steel->shear_m_per_s, 3230.0);
  EXPECT_EQ(FindWallMaterial("stainless")->shear_m_per_s, 3100.0);
  EXPECT_EQ(FindWallMaterial("brass"), nullptr);
  WallMaterial bad = *steel;
  bad.shear_m_per_s = 4500.0;  // above cL/√2 = 4186
  try {
    ValidateWallMaterial(bad, "part.material");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "part.material.shear_m_per_s");
  }
}

TEST(WeldPartTest, CircumferentialCoordinatesAreCylindrical) {
  const WeldGeometry g(Circumferential());
  EXPECT_NEAR(g.weld_length_mm(), 2 * kPi * 150.0, 1e-9);
  for (double s : {0.0, 100.0, 500.0, 900.0}) {
    for (double y : {-20.0, 0.0, 15.0}) {
      for (double d : {0.0, 6.0, 12.0}) {
        const Eigen::Vector3d p = g.Point(s, y, d);
        EXPECT_NEAR(std::hypot(p.x(), p.y()), 150.0 - d, 1e-9);
        EXPECT_NEAR(p.z(), 40.0 + y, 1e-12);
        EXPECT_NEAR(std::atan2(p.y(), p.x()),
                    std::remainder(s / 150.0, 2 * kPi), 1e-12);
      }
    }
  }
  // Arc length, not the parameter: a chord of 2R sin(Δs / 2R).
  const double chord = (g.Point(10.0, 0, 0) - g.Point(110.0, 0, 0)).norm();
  EXPECT_NEAR(chord, 300.0 * std::sin(100.0 / 300.0), 1e-9);
}

TEST(WeldPartTest, BranchCoordinatesFollowTheWeldAndTheEllipses) {
  const WeldGeometry g(Branch());
  const WallCylinder w = g.wall();
  // The weld line's length by a fine polyline, independently of ArcLength.
  const Curve c = WeldCurve(Branch().shape);
  double polyline = 0.0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    polyline +=
        (c.eval(2 * kPi * (i + 1) / n).p - c.eval(2 * kPi * i / n).p).norm();
  }
  EXPECT_NEAR(g.weld_length_mm(), polyline, 1e-3);
  for (double s : {0.0, 300.0, 777.0, 1500.0}) {
    const Eigen::Vector3d on_weld = g.Point(s, 0, 0);
    EXPECT_NEAR(std::hypot(on_weld.x(), on_weld.y()), 300.0, 1e-6);
    // Offsets are arc lengths along the sweep: a polyline of 0..20 mm.
    double len = 0.0;
    Eigen::Vector3d prev = on_weld;
    for (int k = 1; k <= 400; ++k) {
      const Eigen::Vector3d p = g.Point(s, 20.0 * k / 400, 0.0);
      len += (p - prev).norm();
      prev = p;
      EXPECT_NEAR(FromAxis(w, p), 350.0, 1e-6);
    }
    EXPECT_NEAR(len, 20.0, 1e-3);
    // Depth along the main pipe's normal.
    EXPECT_NEAR(FromAxis(w, g.Point(s, 8.0, 5.0)), 345.0, 1e-6);
    // The frame is orthonormal, `along` on the side of increasing s (the
    // weld's unit tangent, by differences of arc length).
    const WeldFrame f = g.Frame(s, 4.0);
    const Eigen::Vector3d t =
        (g.Point(s + 0.01, 0, 0) - g.Point(s - 0.01, 0, 0)) / 0.02;
    EXPECT_NEAR(t.norm(), 1.0, 1e-6);
    EXPECT_GT(t.dot(f.along), 0.5);
    EXPECT_NEAR(f.along.dot(f.normal), 0.0, 1e-9);
    EXPECT_NEAR(f.along.dot(f.offset_dir), 0.0, 1e-9);
    EXPECT_NEAR(f.normal.dot(f.offset_dir), 0.0, 1e-6);
  }
}

TEST(WeldPartTest, LongitudinalCoordinatesRunAroundThePipe) {
  WeldPart part = Circumferential();
  part.shape = LongitudinalWeld{.radius_mm = 150.0,
                                .azimuth_rad = 0.3,
                                .z_start_mm = -50.0,
                                .length_mm = 400.0};
  const WeldGeometry g(part);
  EXPECT_EQ(g.weld_length_mm(), 400.0);
  EXPECT_FALSE(g.closed());
  for (double s : {0.0, 120.0, 399.0}) {
    for (double y : {-25.0, 0.0, 18.0}) {
      // (R − d)(cos, sin)(α + y / R), z = z_start + s.
      const Eigen::Vector3d p = g.Point(s, y, 7.0);
      const double a = 0.3 + y / 150.0;
      EXPECT_NEAR((p - Eigen::Vector3d(143.0 * std::cos(a), 143.0 * std::sin(a),
                                       -50.0 + s))
                      .norm(),
                  0.0, 1e-9);
      EXPECT_NEAR(g.Frame(s, y).along.z(), 1.0, 1e-12);
    }
  }
}

TEST(WeldPartTest, GroovesAndZones) {
  const WeldGeometry g(Circumferential());
  // Root 2 mm, bevel 30°, wall 12: top half width 1 + 12 tan 30°.
  EXPECT_NEAR(g.FusionHalfWidth(0.0), 1.0 + 12.0 / std::sqrt(3.0), 1e-12);
  EXPECT_NEAR(g.FusionHalfWidth(12.0), 1.0, 1e-12);
  EXPECT_TRUE(g.InWeldMetal(3.0, 6.0));   // 1 + 6 tan 30 = 4.46
  EXPECT_FALSE(g.InWeldMetal(5.0, 6.0));  // in the HAZ
  EXPECT_TRUE(g.InHaz(5.0, 6.0));
  EXPECT_FALSE(g.InHaz(9.0, 6.0));
  WeldPart narrow = Circumferential();
  narrow.bead.cap_width_mm = 10.0;  // groove top is 15.9 mm
  try {
    WeldGeometry bad(narrow);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "part.bead.cap_width_mm");
  }
  WeldPart elbow = Circumferential();
  elbow.shape = ElbowWeld{.radius_mm = 100, .bend_radius_mm = 300};
  EXPECT_NO_THROW(WeldGeometry{elbow});
  elbow.shape = ElbowWeld{.radius_mm = 100, .bend_radius_mm = 90};
  try {
    WeldGeometry bad(elbow);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "weld.bend_radius_mm");
  }
}

TEST(WeldPartTest, DefectsMustLieInTheMaterial) {
  WeldPart part = Circumferential();
  part.defects = {{"sdh", 100.0, 10.0, 6.0, SideDrilledHole{}},
                  {"pores", 300.0, 0.0, 6.0, Porosity{}},
                  {"lof", 500.0, 0.0, 5.0, LackOfFusion{}},
                  {"root", 700.0, 0.0, 0.0, Notch{}},
                  {"fbh", 800.0, -8.0, 7.0, FlatBottomHole{}}};
  EXPECT_EQ(FieldOf(WeldGeometry(part)), "");
  WeldPart deep = part;
  deep.defects[0].d_mm = 11.0;  // 11 + 1.2 > 12
  EXPECT_EQ(FieldOf(WeldGeometry(deep)), "part.defects[0].d_mm");
  WeldPart outside = part;
  outside.defects[1].y_mm = 5.0;  // porosity leaves the weld metal
  EXPECT_EQ(FieldOf(WeldGeometry(outside)),
            "part.defects[1].cluster_radius_mm");
  WeldPart dup = part;
  dup.defects[2].id = "sdh";
  EXPECT_EQ(FieldOf(WeldGeometry(dup)), "part.defects[2].id");
  WeldPart tall = part;
  std::get<Notch>(tall.defects[3].kind).height_mm = 7.0;
  EXPECT_EQ(FieldOf(WeldGeometry(tall)), "part.defects[3].height_mm");
  WeldPart beyond = part;
  beyond.defects[4].s_mm = 1000.0;  // weld is 942.5 mm
  EXPECT_EQ(FieldOf(WeldGeometry(beyond)), "part.defects[4].s_mm");

  WeldPart branch = Branch();
  branch.defects = {{"sdh", 100.0, -12.0, 7.0, SideDrilledHole{}}};
  EXPECT_EQ(FieldOf(WeldGeometry(branch)), "part.defects[0].y_mm");
  branch.defects[0].y_mm = 12.0;
  EXPECT_EQ(FieldOf(WeldGeometry(branch)), "");
}

TEST(WeldPartTest, DiscretizedDefectsKeepTheirSizeAndPlace) {
  WeldPart part = Circumferential();
  part.defects = {{"sdh", 100.0, 10.0, 6.0, SideDrilledHole{.length_mm = 10.0}},
                  {"fbh", 300.0, -8.0, 7.0, FlatBottomHole{.diameter_mm = 3.0}},
                  {"lof", 500.0, 0.0, 5.0, LackOfFusion{.height_mm = 2.0}},
                  {"pores", 700.0, 0.0, 6.0, Porosity{.count = 5}}};
  const WeldGeometry g(part);
  const auto sc = DiscretizeDefects(g, 0.2, 100000);
  double sdh_len = 0.0, fbh_area = 0.0;
  int pores = 0;
  const WallCylinder w = g.wall();
  for (const Scatterer& s : sc) {
    const double r = FromAxis(w, s.p);
    EXPECT_GE(r, w.inner_radius_mm - 1e-9);
    EXPECT_LE(r, w.outer_radius_mm + 1e-9);
    if (s.defect == 0) sdh_len += s.size;
    if (s.defect == 1) fbh_area += s.size;
    if (s.defect == 3) ++pores;
    if (s.defect == 2) {
      // On the +y fusion face: y = 1 + (12 − d) tan 30°.
      const double d = 150.0 - r;
      EXPECT_NEAR(s.p.z() - 40.0, 1.0 + (12.0 - d) * std::tan(kPi / 6), 1e-9);
      EXPECT_NEAR(d, 5.0, 1.0 + 1e-9);
      // Normal tilted 30° from the offset direction, downwards.
      EXPECT_NEAR(s.dir.z(), std::cos(kPi / 6), 1e-9);
    }
  }
  EXPECT_NEAR(sdh_len, 10.0, 1e-9);
  EXPECT_NEAR(fbh_area, kPi * 1.5 * 1.5, 0.05 * kPi * 1.5 * 1.5);
  EXPECT_EQ(pores, 5);
  EXPECT_THROW(DiscretizeDefects(g, 0.2, 100), Infeasible);
  EXPECT_THROW(DiscretizeDefects(g, 0.0, 100), InvalidArgument);
}

}  // namespace
}  // namespace utcell::welds
