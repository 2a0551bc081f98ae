#pragma once

#include <string>
#include <string_view>
#include <vector>

namespace utcell::ultrasound {

/// An isotropic acoustic medium for the longitudinal wave: the fixed
/// description used by the beam, transmission and A-scan models. Units: m/s,
/// kg/m³, dB/mm, MHz.
struct Material {
  std::string name;
  double velocity_m_per_s = 0.0;  // longitudinal
  double density_kg_per_m3 = 0.0;
  double attenuation_db_per_mm = 0.0;  // at attenuation_ref_mhz
  double attenuation_ref_mhz = 1.0;
  double attenuation_exponent = 1.0;  // alpha(f) = alpha_ref * (f/f_ref)^n

  /// Acoustic impedance rho*c in MRayl (1 MRayl = 1e6 kg/(m² s)).
  double impedance_mrayl() const;
  /// Longitudinal velocity in mm/µs (1 m/s = 0.001 mm/µs).
  double velocity_mm_per_us() const;
  /// Amplitude attenuation in dB/mm at `frequency_mhz` by the power law above.
  /// Throws InvalidArgument("frequency_mhz") unless frequency_mhz > 0.
  double attenuation_db_per_mm_at(double frequency_mhz) const;
  /// Same in neper/mm (amplitude: A = A0 * exp(-alpha_np * d)).
  double attenuation_np_per_mm_at(double frequency_mhz) const;
};

/// Built-in library: "water", "pmma", "gfrp", "aluminium", "steel" (names are
/// lower case; "aluminum" and "acrylic" are accepted as aliases). Values and
/// their sources are in materials.cc. Returns nullptr when the name is unknown.
/// The pointers stay valid for the program's lifetime.
const Material* FindMaterial(std::string_view name);

/// Names of the built-in materials, in library order.
std::vector<std::string> MaterialNames();

/// Throws InvalidArgument(field, msg) when a member lies outside its physical
/// range: velocity_m_per_s 100–12000, density_kg_per_m3 1–25000,
/// attenuation_db_per_mm 0–10, attenuation_ref_mhz 0.1–100,
/// attenuation_exponent 0–3 (NaN is rejected everywhere). `field` is the member
/// name, e.g. "velocity_m_per_s".
void ValidateMaterial(const Material& m);

}  // namespace utcell::ultrasound
