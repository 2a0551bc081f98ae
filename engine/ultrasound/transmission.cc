#include "engine/ultrasound/transmission.h"

#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::ultrasound {
namespace {

void CheckImpedances(double z1, double z2) {
  if (!(z1 > 0.0) || !(z2 > 0.0) || !std::isfinite(z1) || !std::isfinite(z2)) {
    std::ostringstream msg;
    msg << "impedances " << z1 << " and " << z2
        << " MRayl must both be positive and finite";
    throw InvalidArgument("impedance_mrayl", msg.str());
  }
}

}  // namespace

double PressureTransmission(double z1_mrayl, double z2_mrayl) {
  CheckImpedances(z1_mrayl, z2_mrayl);
  return 2.0 * z2_mrayl / (z1_mrayl + z2_mrayl);
}

double PressureReflection(double z1_mrayl, double z2_mrayl) {
  CheckImpedances(z1_mrayl, z2_mrayl);
  return (z2_mrayl - z1_mrayl) / (z1_mrayl + z2_mrayl);
}

double AttenuationFactor(const Material& material, double path_mm,
                         double frequency_mhz) {
  RequireNonNegative(path_mm, "path_mm", " mm must be a finite length >= 0");
  return std::exp(-material.attenuation_np_per_mm_at(frequency_mhz) * path_mm);
}

double TimeOfFlightUs(const WallPath& path, const Material& water,
                      const Material& wall) {
  RequireNonNegative(path.water_path_tx_mm, "water_path_tx_mm",
                     " mm must be a finite length >= 0");
  RequireNonNegative(path.thickness_mm, "thickness_mm",
                     " mm must be a finite length >= 0");
  RequireNonNegative(path.water_path_rx_mm, "water_path_rx_mm",
                     " mm must be a finite length >= 0");
  return (path.water_path_tx_mm + path.water_path_rx_mm) /
             water.velocity_mm_per_us() +
         path.thickness_mm / wall.velocity_mm_per_us();
}

WallTransmission ComputeWallTransmission(const Material& water,
                                         const Material& wall,
                                         double frequency_mhz) {
  ValidateMaterial(water);
  ValidateMaterial(wall);
  WallTransmission wt;
  const double zw = water.impedance_mrayl();
  const double zm = wall.impedance_mrayl();
  wt.t_entry = PressureTransmission(zw, zm);
  wt.t_exit = PressureTransmission(zm, zw);
  wt.r_inner = PressureReflection(zm, zw);
  wt.product = wt.t_entry * wt.t_exit;
  wt.water_np_per_mm = water.attenuation_np_per_mm_at(frequency_mhz);
  wt.wall_np_per_mm = wall.attenuation_np_per_mm_at(frequency_mhz);
  return wt;
}

int WallEchoes(const WallPath& path, const Material& water,
               const Material& wall, const WallTransmission& wt,
               std::span<Echo> out) {
  const double tof = TimeOfFlightUs(path, water, wall);
  const double round_trip_us =
      2.0 * path.thickness_mm / wall.velocity_mm_per_us();
  double amplitude =
      wt.product * std::exp(-wt.water_np_per_mm * (path.water_path_tx_mm +
                                                   path.water_path_rx_mm) -
                            wt.wall_np_per_mm * path.thickness_mm);
  const double per_round_trip =
      wt.r_inner * wt.r_inner *
      std::exp(-2.0 * wt.wall_np_per_mm * path.thickness_mm);
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].time_us = tof + static_cast<double>(i) * round_trip_us;
    out[i].amplitude = amplitude;
    amplitude *= per_round_trip;
  }
  return static_cast<int>(out.size());
}

}  // namespace utcell::ultrasound
