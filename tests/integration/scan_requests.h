// The scan request shared by the integration tests that run through-
// transmission scans on the emulated dual_staubli cell (seed 000 §5.2).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <utility>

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

/// Seed 001's meander beside a weld, as welds/plan takes it: sweeps of
/// `length` mm every `spacing` mm, starting `offset` mm from the centre line,
/// 1 mm resolution, 50 mm/s.
inline nlohmann::json WeldMeander(double offset, double length,
                                  double spacing = 2) {
  return {{"type", "meander"},         {"sweep_spacing_mm", spacing},
          {"sweep_length_mm", length}, {"sweep_offset_mm", offset},
          {"resolution_mm", 1},        {"speed_mm_per_s", 50}};
}

/// A pulse-echo inspection (mode pulse_echo_weld) of the circumferential
/// weld of a 150 mm radius pipe at z = 0, along `motion`, with `inspection`
/// (wall, material, defects, ...).
inline nlohmann::json CircumferentialWeldInspection(nlohmann::json motion,
                                                    nlohmann::json inspection) {
  return {{"mode", "pulse_echo_weld"},
          {"weld",
           {{"type", "pipe_circumferential_weld"},
            {"radius_mm", 150},
            {"z_mm", 0}}},
          {"motion", std::move(motion)},
          {"inspection", std::move(inspection)}};
}

}  // namespace utcell::testing
