#include "engine/parts/defects.h"

#include <gtest/gtest.h>

#include <numbers>

#include "engine/core/errors.h"
#include "engine/parts/shapes.h"

namespace utcell::parts {
namespace {

using Eigen::Vector2d;

std::string Field(const Defect& d, const Surface& s) {
  try {
    ValidateDefect(d, s, "defects[2]");
  } catch (const InvalidArgument& e) {
    return e.field();
  }
  return "none";
}

Defect Disc(double u, double v, double diameter, double depth = 0,
            double transmission = 0) {
  Defect d;
  d.type = DefectType::kDisc;
  d.surface = "x+";
  d.center_mm = {u, v};
  d.diameter_mm = diameter;
  d.depth_mm = depth;
  d.transmission = transmission;
  return d;
}

Defect Polygon(std::vector<Vector2d> vertices) {
  Defect d;
  d.type = DefectType::kPolygon;
  d.surface = "x+";
  d.vertices_mm = std::move(vertices);
  return d;
}

TEST(Defects, PaperDefectsAreValid) {
  const auto box = MakeSurfaces(PaperBox());
  const Surface& wall = *box[1];
  // §5.2: discs of 3, 4, 5 mm and a triangle of base 10 mm, height 25 mm.
  for (double d : {3.0, 4.0, 5.0})
    EXPECT_EQ(Field(Disc(200, 200, d), wall), "none");
  const Defect tri = Polygon({{300, 190}, {310, 190}, {305, 215}});
  EXPECT_EQ(Field(tri, wall), "none");
  EXPECT_DOUBLE_EQ(PolygonArea(tri.vertices_mm), 125.0);
  // §5.3: flat-bottom holes 10 mm deep in the 25 mm tube wall.
  const auto tube = MakeSurfaces(PaperTube());
  Defect fbh = Disc(700, 50, 5, 10);
  fbh.type = DefectType::kFlatBottomHole;
  fbh.surface = "outer";
  EXPECT_EQ(Field(fbh, *tube[0]), "none");
}

TEST(Defects, ValidationNamesTheField) {
  const auto box = MakeSurfaces(PaperBox());
  const Surface& wall = *box[1];
  EXPECT_EQ(Field(Disc(200, 200, 0), wall), "defects[2].diameter_mm");
  EXPECT_EQ(Field(Disc(200, 200, NAN), wall), "defects[2].diameter_mm");
  EXPECT_EQ(Field(Disc(1, 200, 3), wall), "defects[2].center_mm");  // pokes out
  EXPECT_EQ(Field(Disc(200, 399, 3), wall), "defects[2].center_mm");
  EXPECT_EQ(Field(Disc(200, 200, 3, 12), wall), "defects[2].depth_mm");
  EXPECT_EQ(Field(Disc(200, 200, 3, -0.1), wall), "defects[2].depth_mm");
  EXPECT_EQ(Field(Disc(200, 200, 3, 11.9), wall), "none");
  EXPECT_EQ(Field(Disc(200, 200, 3, 0, 1.1), wall), "defects[2].transmission");
  EXPECT_EQ(Field(Disc(200, 200, 3, 0, -0.1), wall), "defects[2].transmission");
  Defect fbh = Disc(200, 200, 3, 0);
  fbh.type = DefectType::kFlatBottomHole;
  EXPECT_EQ(Field(fbh, wall), "defects[2].depth_mm");  // FBH depth must be > 0
  EXPECT_EQ(Field(Polygon({{1, 1}, {2, 2}}), wall), "defects[2].vertices_mm");
  EXPECT_EQ(Field(Polygon({{1, 1}, {2, 2}, {3, 3}}), wall),
            "defects[2].vertices_mm");  // collinear: zero area
  // A bow tie crosses itself.
  EXPECT_EQ(Field(Polygon({{10, 10}, {20, 20}, {20, 10}, {10, 20}}), wall),
            "defects[2].vertices_mm");
  EXPECT_EQ(Field(Polygon({{10, 10}, {20, 10}, {20, 20}, {10, 20}}), wall),
            "none");
  EXPECT_EQ(Field(Polygon({{10, 10}, {600, 10}, {20, 20}}), wall),
            "defects[2].vertices_mm[1]");
  EXPECT_EQ(Field(Polygon({{10, 10}, {NAN, 10}, {20, 20}}), wall),
            "defects[2].vertices_mm[1]");
  // Periodic v: a disc across the tube's seam is fine.
  const auto tube = MakeSurfaces(PaperTube());
  Defect seam = Disc(700, 0.5, 5, 1);
  seam.surface = "outer";
  EXPECT_EQ(Field(seam, *tube[0]), "none");
}

TEST(Defects, SimplePolygonAndContainment) {
  EXPECT_TRUE(IsSimplePolygon({{0, 0}, {4, 0}, {4, 4}, {2, 1}, {0, 4}}));
  EXPECT_FALSE(IsSimplePolygon({{0, 0}, {4, 0}, {4, 4}, {0, 0}, {0, 4}}));
  EXPECT_FALSE(IsSimplePolygon({{0, 0}, {4, 0}, {2, 0}}));  // folds back
  const UvBounds b{0, 100, 0, 100, false};
  const Defect tri = Polygon({{0, 0}, {10, 0}, {5, 25}});
  EXPECT_TRUE(ContainsUv(tri, b, 5, 10));
  EXPECT_FALSE(ContainsUv(tri, b, 1, 20));
  const Defect disc = Disc(50, 50, 4);
  EXPECT_TRUE(ContainsUv(disc, b, 51.9, 50));
  EXPECT_FALSE(ContainsUv(disc, b, 52.1, 50));
  const UvBounds ring{0, 100, 0, 100, true};
  const Defect seam = Disc(50, 99, 4);
  EXPECT_TRUE(ContainsUv(seam, ring, 50, 0.5));
  EXPECT_FALSE(ContainsUv(seam, b, 50, 0.5));
  DefectType t;
  EXPECT_TRUE(ParseDefectType("flat_bottom_hole", t));
  EXPECT_EQ(t, DefectType::kFlatBottomHole);
  EXPECT_FALSE(ParseDefectType("crack", t));
}

}  // namespace
}  // namespace utcell::parts
