#include "engine/ultrasound/materials.h"

#include <array>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::ultrasound {
namespace {

// dB → neper for amplitude: 1 Np = 20/ln(10) dB.
constexpr double kNpPerDb = 0.11512925464970229;

// Built-in library. Typical room-temperature values; every one is a parameter
// of the model, so a job can pass its own Material instead.
const std::array<Material, 5>& Library() {
  static const std::array<Material, 5> library = {{
      // Water at 20 °C: c = 1480 m/s, rho = 998 kg/m³ (reference §4).
      // Attenuation 2.17e-3 f² dB/cm (f in MHz), i.e. 2.17e-4 dB/mm at 1 MHz
      // with a square law (≈ 0.011 dB/cm at 2.25 MHz).
      {"water", 1480.0, 998.0, 2.17e-4, 1.0, 2.0},
      // PMMA (acrylic): c = 2700 m/s (reference §4: 2670–2730), rho = 1180
      // kg/m³, Z = 3.19 MRayl, which gives the reference's T12 = 1.36 and
      // T21 = 0.635. Attenuation: no public figure pinned down; typical
      // published values are ~0.1–0.3 dB/mm at 2–5 MHz, about linear in f.
      // Assumed: 0.12 dB/mm at 2.25 MHz, exponent 1.
      {"pmma", 2700.0, 1180.0, 0.12, 2.25, 1.0},
      // Glass-fibre/epoxy, filament wound, through thickness (reference §4:
      // c 2900–3650 m/s, rho 1900–2000 kg/m³, Z 6–7 MRayl). Assumed:
      // c = 3200 m/s, rho = 1950 kg/m³ (Z = 6.24 MRayl), attenuation 0.4
      // dB/mm at 2.25 MHz with exponent 1.5 (fibre scattering grows faster
      // than linearly). Typical-order values, not the paper's part.
      {"gfrp", 3200.0, 1950.0, 0.4, 2.25, 1.5},
      // Aluminium (rolled alloy): c = 6320 m/s, rho = 2700 kg/m³ (standard
      // NDT tables); ~0.002 dB/mm at 5 MHz (fine grain), linear law assumed.
      {"aluminium", 6320.0, 2700.0, 0.002, 5.0, 1.0},
      // Carbon steel: c = 5920 m/s, rho = 7850 kg/m³ (standard NDT tables);
      // ~0.004 dB/mm at 5 MHz for fine-grained plate, linear law assumed.
      {"steel", 5920.0, 7850.0, 0.004, 5.0, 1.0},
  }};
  return library;
}

}  // namespace

double Material::impedance_mrayl() const {
  return density_kg_per_m3 * velocity_m_per_s / 1e6;
}

double Material::velocity_mm_per_us() const { return velocity_m_per_s * 1e-3; }

double Material::attenuation_db_per_mm_at(double frequency_mhz) const {
  if (!(frequency_mhz > 0.0) || !std::isfinite(frequency_mhz)) {
    std::ostringstream msg;
    msg << "frequency_mhz = " << frequency_mhz
        << " must be a positive finite frequency in MHz";
    throw InvalidArgument("frequency_mhz", msg.str());
  }
  return attenuation_db_per_mm *
         std::pow(frequency_mhz / attenuation_ref_mhz, attenuation_exponent);
}

double Material::attenuation_np_per_mm_at(double frequency_mhz) const {
  return attenuation_db_per_mm_at(frequency_mhz) * kNpPerDb;
}

const Material* FindMaterial(std::string_view name) {
  if (name == "aluminum") name = "aluminium";
  if (name == "acrylic") name = "pmma";
  for (const Material& m : Library()) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

std::vector<std::string> MaterialNames() {
  std::vector<std::string> names;
  for (const Material& m : Library()) names.push_back(m.name);
  return names;
}

void ValidateMaterial(const Material& m) {
  RequireInRange(m.velocity_m_per_s, 100.0, 12000.0, "velocity_m_per_s", "m/s");
  RequireInRange(m.density_kg_per_m3, 1.0, 25000.0, "density_kg_per_m3",
                 "kg/m3");
  RequireInRange(m.attenuation_db_per_mm, 0.0, 10.0, "attenuation_db_per_mm",
                 "dB/mm");
  RequireInRange(m.attenuation_ref_mhz, 0.1, 100.0, "attenuation_ref_mhz",
                 "MHz");
  RequireInRange(m.attenuation_exponent, 0.0, 3.0, "attenuation_exponent");
}

}  // namespace utcell::ultrasound
