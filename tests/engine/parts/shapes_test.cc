#include "engine/parts/shapes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "engine/core/errors.h"

namespace utcell::parts {
namespace {

using Eigen::Vector3d;

std::vector<std::shared_ptr<const Surface>> AllSurfaces() {
  std::vector<std::shared_ptr<const Surface>> all;
  for (auto s : MakeSurfaces(PlateShape{300, 200, 10})) all.push_back(s);
  for (auto s : MakeSurfaces(PaperBox())) all.push_back(s);
  for (auto s : MakeSurfaces(PaperTube())) all.push_back(s);
  return all;
}

// A point inside the material or cavity, for the outward test.
Vector3d Interior(const Surface& s) {
  if (s.bounds().u_max_mm == 300) return Vector3d(150, 100, -5);  // the plate
  if (s.name() == "outer") return Vector3d(0, 0, 0);              // on the axis
  return Vector3d(260, 250, 200);                                 // box centre
}

TEST(Shapes, RoundTripUnitOutwardNormalsAndTangents) {
  std::mt19937 rng(7);
  for (const auto& s : AllSurfaces()) {
    const UvBounds b = s->bounds();
    std::uniform_real_distribution<double> du(b.u_min_mm, b.u_max_mm);
    std::uniform_real_distribution<double> dv(b.v_min_mm, b.v_max_mm);
    for (int i = 0; i < 500; ++i) {
      const double u = du(rng), v = dv(rng);
      const SurfacePoint sp = s->Evaluate(u, v);
      const SurfaceProjection pr = s->Project(sp.p_W);
      EXPECT_NEAR(pr.u_mm, u, 1e-9) << s->name();
      EXPECT_NEAR(pr.v_mm, v, 1e-9) << s->name();
      EXPECT_NEAR(pr.distance_mm, 0.0, 1e-9);
      EXPECT_NEAR(sp.n_W.norm(), 1.0, 1e-12);
      const Vector3d c = Interior(*s);
      Vector3d radial = sp.p_W - c;
      if (s->name() == "outer") radial.z() = 0;
      EXPECT_GT(sp.n_W.dot(radial), 0.0) << s->name() << " normal not outward";
      // Tangents: central differences of the map, and perpendicular to n.
      const double h = 1e-4;
      if (u - h >= b.u_min_mm && u + h <= b.u_max_mm) {
        const Vector3d fd =
            (s->Evaluate(u + h, v).p_W - s->Evaluate(u - h, v).p_W) / (2 * h);
        EXPECT_NEAR((fd - sp.du_W).norm(), 0.0, 1e-6);
      }
      if (v - h >= b.v_min_mm && v + h <= b.v_max_mm) {
        const Vector3d fd =
            (s->Evaluate(u, v + h).p_W - s->Evaluate(u, v - h).p_W) / (2 * h);
        EXPECT_NEAR((fd - sp.dv_W).norm(), 0.0, 1e-6);
      }
      EXPECT_NEAR(sp.n_W.dot(sp.du_W), 0.0, 1e-12);
      EXPECT_NEAR(sp.n_W.dot(sp.dv_W), 0.0, 1e-12);
      // Off-surface queries project back along the normal.
      const SurfaceProjection off = s->Project(sp.p_W + 3.0 * sp.n_W);
      EXPECT_NEAR(off.distance_mm, 3.0, 1e-9);
      EXPECT_NEAR(off.u_mm, u, 1e-9);
    }
  }
}

TEST(Shapes, BoxWallsFollowTheApiFrames) {
  const auto s = MakeSurfaces(PaperBox());
  ASSERT_EQ(s.size(), 5u);
  EXPECT_EQ(s[0]->name(), "x-");
  EXPECT_EQ(s[1]->name(), "x+");
  EXPECT_EQ(s[4]->name(), "bottom");
  // x+ wall: u = y from the lower-y outer edge, v = z, on x = L.
  const SurfacePoint p = s[1]->Evaluate(150, 250);
  EXPECT_TRUE(p.p_W.isApprox(Vector3d(520, 150, 250)));
  EXPECT_TRUE(p.n_W.isApprox(Vector3d::UnitX()));
  EXPECT_TRUE(s[2]->Evaluate(10, 20).p_W.isApprox(Vector3d(10, 0, 20)));
  EXPECT_TRUE(s[2]->Evaluate(10, 20).n_W.isApprox(-Vector3d::UnitY()));
  EXPECT_TRUE(s[3]->Evaluate(10, 20).p_W.isApprox(Vector3d(10, 500, 20)));
  EXPECT_TRUE(s[4]->Evaluate(10, 20).p_W.isApprox(Vector3d(10, 20, 0)));
  EXPECT_EQ(s[1]->bounds().u_max_mm, 500);
  EXPECT_EQ(s[1]->bounds().v_max_mm, 400);
  EXPECT_EQ(s[2]->bounds().u_max_mm, 520);
}

TEST(Shapes, BoxWallCrossing) {
  const auto s = MakeSurfaces(PaperBox());
  // Mid-wall: one 12 mm wall, then the cavity (where the master probe is).
  const WallCrossing c = s[1]->CrossWall(250, 200);
  EXPECT_DOUBLE_EQ(c.thickness_mm, 12.0);
  EXPECT_TRUE(c.exit_W.isApprox(Vector3d(508, 250, 200)));
  // Behind the y- wall (u < t) or below the floor (v < t) the beam stays in
  // material across the whole box.
  EXPECT_DOUBLE_EQ(s[1]->CrossWall(5, 200).thickness_mm, 520.0);
  EXPECT_DOUBLE_EQ(s[1]->CrossWall(250, 6).thickness_mm, 520.0);
  EXPECT_DOUBLE_EQ(s[4]->CrossWall(260, 250).thickness_mm, 12.0);
  EXPECT_DOUBLE_EQ(s[4]->CrossWall(6, 250).thickness_mm, 400.0);
}

TEST(Shapes, TubeVIsArcLengthOnTheOuterSurface) {
  const auto s = MakeSurfaces(PaperTube());
  const Surface& t = *s[0];
  EXPECT_NEAR(t.bounds().v_max_mm, std::numbers::pi * 250.0, 1e-12);
  EXPECT_TRUE(t.bounds().v_periodic);
  // v = 0 at +x, counter-clockwise about +z: a quarter turn reaches +y.
  EXPECT_TRUE(t.Evaluate(0, 0).p_W.isApprox(Vector3d(125, 0, 0)));
  EXPECT_NEAR(
      (t.Evaluate(10, std::numbers::pi * 125 / 2).p_W - Vector3d(0, 125, 10))
          .norm(),
      0.0, 1e-12);
  // Arc length between v = 100 and v = 400: a fine polyline approaches 300 mm.
  double length = 0;
  Vector3d prev = t.Evaluate(50, 100).p_W;
  for (int i = 1; i <= 30000; ++i) {
    const Vector3d p = t.Evaluate(50, 100 + 300.0 * i / 30000).p_W;
    length += (p - prev).norm();
    prev = p;
  }
  EXPECT_NEAR(length, 300.0, 1e-5);
  EXPECT_DOUBLE_EQ(t.LineLength(ScanAxis::kV, 50, 100, 400), 300.0);
  const WallCrossing c = t.CrossWall(500, 200);
  EXPECT_DOUBLE_EQ(c.thickness_mm, 25.0);
  EXPECT_NEAR(Eigen::Vector2d(c.exit_W.x(), c.exit_W.y()).norm(), 100.0, 1e-9);
  // The closed end of the paper's tube (open_ends = 1) at z = 0.
  EXPECT_DOUBLE_EQ(t.CrossWall(10, 200).thickness_mm, 250.0);
}

TEST(Shapes, PlateTopAndBottom) {
  const auto s = MakeSurfaces(PlateShape{300, 200, 10});
  EXPECT_TRUE(s[0]->Evaluate(1, 2).p_W.isApprox(Vector3d(1, 2, 0)));
  EXPECT_TRUE(s[0]->Evaluate(1, 2).n_W.isApprox(Vector3d::UnitZ()));
  EXPECT_TRUE(s[1]->Evaluate(1, 2).p_W.isApprox(Vector3d(1, 2, -10)));
  const WallCrossing c = s[0]->CrossWall(1, 2);
  EXPECT_TRUE(c.exit_W.isApprox(Vector3d(1, 2, -10)));
  EXPECT_TRUE(s[1]->CrossWall(1, 2).exit_W.isApprox(Vector3d(1, 2, 0)));
}

TEST(Shapes, OutsideBoundsThrows) {
  const auto s = MakeSurfaces(PlateShape{300, 200, 10});
  EXPECT_THROW(s[0]->Evaluate(301, 0), InvalidArgument);
  try {
    s[0]->Evaluate(10, -1);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "v_mm");
  }
  // Periodic v wraps on the tube.
  const auto t = MakeSurfaces(PaperTube());
  const double c = std::numbers::pi * 250;
  EXPECT_NEAR((t[0]->Evaluate(1, c + 5).p_W - t[0]->Evaluate(1, 5).p_W).norm(),
              0, 1e-9);
}

TEST(Shapes, InvalidShapesNameTheField) {
  const auto field = [](auto shape) {
    try {
      ValidateShape(shape);
    } catch (const InvalidArgument& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field(PlateShape{0, 1, 1}), "shape.length_mm");
  EXPECT_EQ(field(PlateShape{1, NAN, 1}), "shape.width_mm");
  EXPECT_EQ(field(SemiEnclosedBoxShape{100, 100, 100, 50}),
            "shape.thickness_mm");
  EXPECT_EQ(field(TubeShape{100, 50, 100, 2}), "shape.thickness_mm");
  EXPECT_EQ(field(TubeShape{100, 10, 100, 3}), "shape.open_ends");
  EXPECT_EQ(field(PaperBox()), "none");
  EXPECT_EQ(field(PaperTube()), "none");
}

}  // namespace
}  // namespace utcell::parts
