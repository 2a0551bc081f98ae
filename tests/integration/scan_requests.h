// The scan request shared by the integration tests that run through-
// transmission scans on the emulated dual_staubli cell (seed 000 §5.2).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace utcell::testing {

/// A through-transmission scan of u ∈ [u0, u1], v ∈ [v0, v1] on the x+ wall,
/// zigzag along u, step = sampling pitch, the paper's 2.25 MHz 12.7 mm probes
/// at the optimal water path, 50 MHz × 20 µs records, emulation seed 1 on
/// `clock` ("fast" or "realtime"). Other surfaces: override /scan/surface.
inline nlohmann::json RasterScanJob(const std::string& part_id, double u0,
                                    double u1, double v0, double v1,
                                    double pitch, double speed,
                                    const std::string& clock) {
  return {
      {"mode", "through_transmission"},
      {"part_id", part_id},
      {"scan",
       {{"surface", "x+"},
        {"region_mm", {{"u", {u0, u1}}, {"v", {v0, v1}}}},
        {"pattern", "zigzag"},
        {"scan_axis", "u"},
        {"step_pitch_mm", pitch},
        {"sampling_pitch_mm", pitch},
        {"speed_mm_per_s", speed}}},
      {"cell", {{"preset", "dual_staubli"}, {"master_tool", "extension_arm"}}},
      {"ultrasound",
       {{"probe",
         {{"frequency_mhz", 2.25},
          {"element_diameter_mm", 12.7},
          {"bandwidth", 0.6}}},
        {"water_path_mm", "optimal"},
        {"gain_db", 20},
        {"sample_rate_mhz", 50},
        {"record_length_us", 20}}},
      {"emulation", {{"clock", clock}, {"seed", 1}}}};
}

}  // namespace utcell::testing
