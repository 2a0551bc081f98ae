#include "engine/ultrasound/materials.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

TEST(MaterialsTest, LibraryHasTheRequiredMaterials) {
  for (const char* name : {"water", "pmma", "gfrp", "aluminium", "steel"}) {
    const Material* m = FindMaterial(name);
    ASSERT_NE(m, nullptr) << name;
    EXPECT_EQ(m->name, name);
    EXPECT_NO_THROW(ValidateMaterial(*m)) << name;
  }
  EXPECT_EQ(FindMaterial("unobtainium"), nullptr);
  EXPECT_EQ(FindMaterial("aluminum"), FindMaterial("aluminium"));
  EXPECT_EQ(FindMaterial("acrylic"), FindMaterial("pmma"));
  EXPECT_EQ(MaterialNames().size(), 5u);
  EXPECT_EQ(MaterialNames().front(), "water");
}

TEST(MaterialsTest, ImpedancesMatchReferenceTable) {
  // shared/reference/ultrasound.md §4.
  EXPECT_NEAR(FindMaterial("water")->impedance_mrayl(), 1.48, 0.01);
  const double z_pmma = FindMaterial("pmma")->impedance_mrayl();
  EXPECT_GE(z_pmma, 3.15);
  EXPECT_LE(z_pmma, 3.23);
  const double z_gfrp = FindMaterial("gfrp")->impedance_mrayl();
  EXPECT_GE(z_gfrp, 6.0);
  EXPECT_LE(z_gfrp, 7.0);
  EXPECT_NEAR(FindMaterial("water")->velocity_mm_per_us(), 1.48, 1e-12);
}

TEST(MaterialsTest, WaterAttenuationFollowsSquareLaw) {
  const Material& w = *FindMaterial("water");
  // 2.17e-3 f² dB/cm: 0.011 dB/cm at 2.25 MHz.
  EXPECT_NEAR(w.attenuation_db_per_mm_at(2.25) * 10.0, 0.011, 0.0002);
  EXPECT_NEAR(w.attenuation_db_per_mm_at(10.0) * 10.0, 0.217, 1e-9);
  EXPECT_NEAR(w.attenuation_np_per_mm_at(1.0), 2.17e-4 * std::log(10.0) / 20.0,
              1e-12);
}

TEST(MaterialsTest, PowerLaw) {
  Material m{"x", 2000, 1000, 0.5, 2.0, 1.5};
  EXPECT_NEAR(m.attenuation_db_per_mm_at(2.0), 0.5, 1e-12);
  EXPECT_NEAR(m.attenuation_db_per_mm_at(8.0), 0.5 * 8.0, 1e-12);
  EXPECT_THROW(m.attenuation_db_per_mm_at(0.0), InvalidArgument);
  EXPECT_THROW(m.attenuation_db_per_mm_at(-1.0), InvalidArgument);
}

TEST(MaterialsTest, ValidationNamesTheField) {
  const Material good{"x", 2000, 1000, 0.5, 2.0, 1.0};
  EXPECT_NO_THROW(ValidateMaterial(good));
  auto field_of = [](const Material& m) {
    try {
      ValidateMaterial(m);
    } catch (const InvalidArgument& e) {
      return e.field();
    }
    return std::string("none");
  };
  Material m = good;
  m.velocity_m_per_s = 50;
  EXPECT_EQ(field_of(m), "velocity_m_per_s");
  m = good;
  m.velocity_m_per_s = 13000;
  EXPECT_EQ(field_of(m), "velocity_m_per_s");
  m = good;
  m.density_kg_per_m3 = 0.5;
  EXPECT_EQ(field_of(m), "density_kg_per_m3");
  m = good;
  m.attenuation_db_per_mm = -0.1;
  EXPECT_EQ(field_of(m), "attenuation_db_per_mm");
  m = good;
  m.attenuation_ref_mhz = 200;
  EXPECT_EQ(field_of(m), "attenuation_ref_mhz");
  m = good;
  m.attenuation_exponent = 3.5;
  EXPECT_EQ(field_of(m), "attenuation_exponent");
  m = good;
  m.velocity_m_per_s = std::nan("");
  EXPECT_EQ(field_of(m), "velocity_m_per_s");
}

}  // namespace
}  // namespace utcell::ultrasound
