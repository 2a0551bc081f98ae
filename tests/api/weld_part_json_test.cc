#include "api/weld_part_json.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "api/problem.h"

namespace utcell::api {
namespace {

using nlohmann::json;

std::vector<welds::WeldDefect> Decode(const json& defects,
                                      std::vector<std::string>* errors) {
  const json body = {{"defects", defects}};
  Validator v(body);
  std::vector<welds::WeldDefect> out;
  DecodeWeldDefects(v, "/defects", &out);
  for (const FieldError& f : v.errors()) errors->push_back(f.pointer);
  return out;
}

// Every defect type with its defaults written out, and read back to the
// same defects.
TEST(WeldPartJson, DefectsRoundTripWithTheirDefaults) {
  const json given = json::parse(R"([
    {"id": "a", "type": "side_drilled_hole", "s_mm": 1, "y_mm": 2, "d_mm": 3},
    {"id": "b", "type": "flat_bottom_hole", "s_mm": 1, "d_mm": 3},
    {"id": "c", "type": "notch", "s_mm": 1, "position": "cap"},
    {"id": "d", "type": "lack_of_fusion", "s_mm": 1, "d_mm": 4},
    {"id": "e", "type": "porosity", "s_mm": 1, "d_mm": 4, "seed": 7}])");
  std::vector<std::string> errors;
  const auto defects = Decode(given, &errors);
  ASSERT_TRUE(errors.empty());
  const json written = WeldDefectsJson(defects);
  EXPECT_EQ(written[0]["diameter_mm"], 2.4);
  EXPECT_EQ(written[0]["length_mm"], 10.0);
  EXPECT_EQ(written[1]["tilt_deg"], 60.0);
  EXPECT_EQ(written[1]["y_mm"], 0.0);
  EXPECT_EQ(written[2]["position"], "cap");
  EXPECT_EQ(written[2]["height_mm"], 1.0);
  EXPECT_EQ(written[3]["side"], 1);
  EXPECT_EQ(written[4]["count"], 8);
  EXPECT_EQ(written[4]["seed"], 7);
  const auto again = Decode(written, &errors);
  ASSERT_TRUE(errors.empty());
  EXPECT_EQ(WeldDefectsJson(again), written);
}

TEST(WeldPartJson, MaterialByNameOrObject) {
  const json body = {{"a", "stainless_steel"},
                     {"b", "brass"},
                     {"c", 3},
                     {"d",
                      {{"name", "x"},
                       {"longitudinal_m_per_s", 6000},
                       {"shear_m_per_s", 3300},
                       {"density_kg_per_m3", 7800},
                       {"longitudinal_db_per_mm", 0.01},
                       {"shear_db_per_mm", 0.03},
                       {"attenuation_exponent", 2}}}};
  Validator v(body);
  const auto a = DecodeWallMaterial(v, "/a", true);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->shear_m_per_s, 3100.0);
  EXPECT_EQ(WallMaterialJson(*a)["density_kg_per_m3"], 7900.0);
  EXPECT_FALSE(DecodeWallMaterial(v, "/b", true));
  EXPECT_FALSE(DecodeWallMaterial(v, "/c", true));
  EXPECT_FALSE(DecodeWallMaterial(v, "/missing", false));
  const auto d = DecodeWallMaterial(v, "/d", true);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->attenuation_exponent, 2.0);
  EXPECT_EQ(d->attenuation_ref_mhz, 5.0);
  ASSERT_EQ(v.errors().size(), 2u);
  EXPECT_EQ(v.errors()[0].pointer, "/b");
  EXPECT_EQ(v.errors()[1].pointer, "/c");
}

TEST(WeldPartJson, EngineFieldsAsPartPointers) {
  EXPECT_EQ(WeldPartFieldPointer("part.defects[2].d_mm"), "/defects/2/d_mm");
  EXPECT_EQ(WeldPartFieldPointer("part.wall_mm"), "/wall_mm");
  EXPECT_EQ(WeldPartFieldPointer("part.bead.cap_width_mm"),
            "/bead/cap_width_mm");
  EXPECT_EQ(WeldPartFieldPointer("part.bead.haz_width_mm"), "/haz_mm");
  EXPECT_EQ(WeldPartFieldPointer("part.material.shear_m_per_s"),
            "/material/shear_m_per_s");
  EXPECT_EQ(WeldPartFieldPointer("part.shape"), "/shape/type");
}

}  // namespace
}  // namespace utcell::api
