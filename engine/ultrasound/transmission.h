#pragma once

#include <span>

#include "engine/ultrasound/materials.h"

namespace utcell::ultrasound {

/// Plane-wave pressure transmission coefficient from medium 1 into medium 2 at
/// normal incidence, 2 Z2 / (Z1 + Z2). Impedances in MRayl, both > 0 (throws
/// InvalidArgument("impedance_mrayl") otherwise).
double PressureTransmission(double z1_mrayl, double z2_mrayl);

/// Plane-wave pressure reflection coefficient for a wave in medium 1 meeting
/// medium 2, (Z2 − Z1) / (Z1 + Z2). Same preconditions.
double PressureReflection(double z1_mrayl, double z2_mrayl);

/// Amplitude factor exp(−alpha(f) · path) for `path_mm` of `material` at
/// `frequency_mhz`. Throws InvalidArgument("path_mm") for a negative path,
/// ("frequency_mhz") for f <= 0.
double AttenuationFactor(const Material& material, double path_mm,
                         double frequency_mhz);

/// A water–wall–water sandwich traversed at normal incidence.
struct WallPath {
  double water_path_tx_mm = 0.0;  // transmitter face → wall entry
  double thickness_mm = 0.0;      // path inside the wall
  double water_path_rx_mm = 0.0;  // wall exit → receiver face
};

/// Time of flight through the cell in µs: (z1 + z2)/c_water + d/c_wall.
/// Throws InvalidArgument for a negative length ("water_path_tx_mm", ...).
double TimeOfFlightUs(const WallPath& path, const Material& water,
                      const Material& wall);

/// Per-job constants of the sandwich: interface coefficients and attenuation.
struct WallTransmission {
  double t_entry = 0.0;  // T12, water → wall
  double t_exit = 0.0;   // T21, wall → water
  double r_inner =
      0.0;  // R at each inner face (wall side), (Zw − Zm)/(Zw + Zm)
  double product = 0.0;  // T12 · T21
  double water_np_per_mm =
      0.0;  // amplitude attenuation at the centre frequency
  double wall_np_per_mm = 0.0;
};

/// Throws InvalidArgument from ValidateMaterial and for frequency_mhz <= 0.
WallTransmission ComputeWallTransmission(const Material& water,
                                         const Material& wall,
                                         double frequency_mhz);

/// One arrival of the through-transmitted signal: the direct pulse (index 0)
/// and the reverberations inside the wall (index k: R^{2k}, delayed 2kd/c,
/// attenuated over 2kd).
struct Echo {
  double time_us = 0.0;
  double amplitude = 0.0;  // signed, relative to a unit incident plane wave
};

/// Fills out[0..n) with the direct arrival and n − 1 reverberation echoes, n =
/// out.size(); includes interface coefficients and attenuation in water and
/// wall (plane waves, no diffraction). Returns n. Throws like TimeOfFlightUs.
int WallEchoes(const WallPath& path, const Material& water,
               const Material& wall, const WallTransmission& wt,
               std::span<Echo> out);

}  // namespace utcell::ultrasound
