#include "engine/parts/part.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"

namespace utcell::parts {
namespace {

Defect Disc(const std::string& surface, double u, double v, double diameter,
            double depth = 0) {
  Defect d;
  d.surface = surface;
  d.center_mm = {u, v};
  d.diameter_mm = diameter;
  d.depth_mm = depth;
  return d;
}

TEST(Part, PaperBoxWithDefects) {
  const ultrasound::Material* pmma = ultrasound::FindMaterial("pmma");
  ASSERT_NE(pmma, nullptr);
  const Part part = MakePart("box", PaperBox(), *pmma,
                             {Disc("x+", 200, 200, 3), Disc("x+", 250, 200, 5),
                              Disc("y-", 100, 100, 4)});
  EXPECT_EQ(part.SurfaceNames(),
            (std::vector<std::string>{"x-", "x+", "y-", "y+", "bottom"}));
  EXPECT_STREQ(ShapeTypeName(part.shape()), "semi_enclosed_box");
  const auto near = part.DefectsNearUv("x+", 201, 200, 0);
  ASSERT_EQ(near.size(), 1u);
  EXPECT_DOUBLE_EQ(near[0].defect->diameter_mm, 3);
  // (225, 200) is 23.5 mm from the 3 mm disc and 22.5 mm from the 5 mm one.
  EXPECT_EQ(part.DefectsNearUv("x+", 225, 200, 22.4).size(), 0u);
  EXPECT_EQ(part.DefectsNearUv("x+", 225, 200, 22.6).size(), 1u);
  EXPECT_EQ(part.DefectsNearUv("x+", 225, 200, 23.6).size(), 2u);
  // A beam along -x through (y, z) = (250, 200) sees the 5 mm disc only.
  const auto beam = part.DefectsNearLine({600, 250, 200}, {-1, 0, 0}, 1.0);
  ASSERT_EQ(beam.size(), 1u);
  EXPECT_DOUBLE_EQ(beam[0].defect->diameter_mm, 5);
  EXPECT_EQ(beam[0].surface->name(), "x+");
  EXPECT_TRUE(beam[0].center_W.isApprox(Eigen::Vector3d(520, 250, 200)));
  // Copies keep valid defect pointers.
  const Part copy = part;
  EXPECT_EQ(copy.DefectsNearUv("y-", 100, 100, 0).at(0).defect,
            &copy.defects()[2]);
}

TEST(Part, ErrorsNameTheField) {
  const ultrasound::Material* gfrp = ultrasound::FindMaterial("gfrp");
  ASSERT_NE(gfrp, nullptr);
  const auto field = [&](Shape shape, std::vector<Defect> defects,
                         ultrasound::Material m) {
    try {
      MakePart("p", std::move(shape), std::move(m), std::move(defects));
    } catch (const InvalidArgument& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field(PaperTube(), {Disc("outer", 700, 10, 3, 10)}, *gfrp), "none");
  EXPECT_EQ(field(PaperTube(), {Disc("inner", 700, 10, 3)}, *gfrp),
            "defects[0].surface");
  EXPECT_EQ(field(PaperTube(), {Disc("outer", 700, 10, 3, 30)}, *gfrp),
            "defects[0].depth_mm");
  EXPECT_EQ(field(TubeShape{250, 25, 0, 2}, {}, *gfrp), "shape.length_mm");
  ultrasound::Material bad = *gfrp;
  bad.velocity_m_per_s = -1;
  EXPECT_EQ(field(PaperTube(), {}, bad), "material.velocity_m_per_s");
  try {
    MakePart("p", PaperTube(), *gfrp, {}).GetSurface("top");
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("outer"), std::string::npos);
  }
}

TEST(Part, MeshPart) {
  TriangleMesh m;
  m.vertices = {{0, 0, 0}, {100, 0, 0}, {100, 50, 0}, {0, 50, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  const auto mesh = std::make_shared<const TriangleMesh>(m);
  const Part part =
      MakePart("sheet", MeshShape{mesh, 3.0}, *ultrasound::FindMaterial("pmma"),
               {Disc("mesh", 0, 0, 4, 1)});
  EXPECT_STREQ(ShapeTypeName(part.shape()), "mesh");
  const Surface& s = part.GetSurface("mesh");
  EXPECT_DOUBLE_EQ(s.wall_thickness_mm(), 3.0);
  EXPECT_NEAR(s.bounds().u_max_mm - s.bounds().u_min_mm, 100, 1e-9);
  EXPECT_EQ(part.DefectsNearLine({50, 25, 10}, {0, 0, -1}, 0).size(), 1u);
}

}  // namespace
}  // namespace utcell::parts
