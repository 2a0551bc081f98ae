#include "api/weld_inspection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "api/problem.h"

namespace utcell::api {
namespace {

using nlohmann::json;

json Request() {
  return {{"mode", "pulse_echo_weld"},
          {"weld",
           {{"type", "pipe_circumferential_weld"},
            {"radius_mm", 150},
            {"z_mm", 0}}},
          {"motion",
           {{"type", "meander"},
            {"sweep_spacing_mm", 2},
            {"sweep_length_mm", 29},
            {"sweep_offset_mm", 11},
            {"resolution_mm", 1}}},
          {"inspection",
           {{"wall_mm", 12},
            {"defects",
             {{{"id", "a"},
               {"type", "side_drilled_hole"},
               {"s_mm", 60},
               {"y_mm", -3},
               {"d_mm", 8}}}}}}};
}

// The pointers of a refused request's errors.
std::vector<std::string> Pointers(const json& body) {
  try {
    ParseWeldInspection(body, 1000000);
  } catch (const ApiError& e) {
    std::vector<std::string> out;
    for (const FieldError& f : e.errors()) out.push_back(f.pointer);
    if (out.empty()) out.push_back("(" + std::string(e.what()) + ")");
    return out;
  }
  return {};
}

TEST(WeldInspectionTest, DefaultsFilledIn) {
  const WeldInspectionSpec s = ParseWeldInspection(Request(), 1000000);
  EXPECT_EQ(s.part.material.name, "steel");
  EXPECT_EQ(s.part.defects.size(), 1u);
  EXPECT_EQ(
      std::get<welds::SideDrilledHole>(s.part.defects[0].kind).diameter_mm,
      2.4);
  // 60° shear in steel from Rexolite: 38.66° (Snell).
  EXPECT_NEAR(s.probe.wedge.angle_deg, 38.66, 0.01);
  // The block scales with the wall: holes at a quarter to 1.75 walls.
  EXPECT_EQ(s.block.hole_depths_mm.front(), 3.0);
  EXPECT_EQ(s.block.hole_depths_mm.back(), 21.0);
  EXPECT_GT(s.settings.record_length_us, 20.0);
  EXPECT_EQ(s.levels.y_near_mm, 11.0);
  EXPECT_EQ(s.levels.y_far_mm, 40.0);
}

TEST(WeldInspectionTest, BadFieldsNamedByPointer) {
  json deep = Request();
  deep["inspection"]["defects"][0]["d_mm"] = 11.5;
  EXPECT_EQ(Pointers(deep),
            std::vector<std::string>{"/inspection/defects/0/d_mm"});
  json unknown = Request();
  unknown["inspection"]["defects"][0]["colour"] = "red";
  EXPECT_EQ(Pointers(unknown),
            std::vector<std::string>{"/inspection/defects/0/colour"});
  json steep = Request();
  steep["inspection"]["probe"] = {{"refracted_angle_deg", 89.5}};
  EXPECT_EQ(Pointers(steep),
            std::vector<std::string>{"/inspection/probe/refracted_angle_deg"});
  json simple = Request();
  simple["motion"] = {{"type", "simple"}, {"resolution_mm", 1}};
  EXPECT_EQ(Pointers(simple), std::vector<std::string>{"/motion/type"});
  json wall = Request();
  wall["inspection"]["wall_mm"] = 0.5;
  EXPECT_EQ(Pointers(wall), std::vector<std::string>{"/inspection/wall_mm"});
  json radius = Request();
  radius["weld"]["radius_mm"] = -1;
  EXPECT_FALSE(Pointers(radius).empty());
  EXPECT_EQ(Pointers(radius)[0].rfind("/weld", 0), 0u);
}

TEST(WeldInspectionTest, SolidOfScalesTheAttenuationToTheFrequency) {
  const welds::WallMaterial& m = *welds::FindWallMaterial("stainless_steel");
  // 0.04 dB/mm at 5 MHz, f²: 0.16 dB/mm at 10 MHz = 0.01842 Np/mm.
  const ultrasound::Solid s = SolidOf(m, 10.0);
  EXPECT_NEAR(s.shear_np_per_mm, 0.16 * 0.1151292546, 1e-9);
  EXPECT_EQ(s.shear_m_per_s, 3100.0);
}

}  // namespace
}  // namespace utcell::api
