#pragma once

// The acquisition settings a scan stores beside its records (the scans
// table's settings_json): what makes one stored A-scan interpretable alone.
// One struct and one codec: the scan stage writes it, the imaging stage and
// the A-scan routes read it.

#include <string>
#include <string_view>

namespace utcell::storage {

struct AcquisitionSettings {
  struct Material {
    std::string name;
    double velocity_m_per_s = 0.0;
    double density_kg_per_m3 = 0.0;
  };
  std::string mode = "through_transmission";
  std::string transmitter = "master";  ///< the probe that transmits
  double frequency_mhz = 0.0;          ///< both probes
  double element_diameter_mm = 0.0;
  double bandwidth = 0.0;  ///< fractional −6 dB bandwidth
  double water_path_tx_mm = 0.0;
  double water_path_rx_mm = 0.0;
  Material water;
  Material wall_material;
  double wall_thickness_mm = 0.0;
  std::string surface;
  double gain_db = 0.0;
  double sample_rate_mhz = 0.0;
  double record_length_us = 0.0;
  double start_us = 0.0;  ///< time of sample 0 after the pulse
  int samples_per_record = 0;
  double nominal_time_of_flight_us = 0.0;
  /// The scan's pitches on the surface; 0 in scans stored before they were
  /// recorded.
  double sampling_pitch_mm = 0.0;
  double step_pitch_mm = 0.0;
  int bits = 0;                  ///< the digitizer's resolution
  int full_scale_counts = 2047;  ///< a 12-bit digitizer's unless stored
};

/// The settings as settings_json: a JSON object with the members above
/// (probe, water, wall and units as nested objects; samples in counts, time
/// in µs, lengths in mm, angles in rad). Never throws (but std::bad_alloc).
std::string EncodeAcquisitionSettings(const AcquisitionSettings& settings);

/// The settings of `json` (what EncodeAcquisitionSettings wrote, or a scan
/// stored by an earlier version, whose missing members keep their
/// defaults). Throws std::invalid_argument when it is not a JSON object or a
/// member has the wrong type.
AcquisitionSettings DecodeAcquisitionSettings(std::string_view json);

}  // namespace utcell::storage
