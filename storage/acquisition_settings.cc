#include "storage/acquisition_settings.h"

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace utcell::storage {
namespace {

nlohmann::json MaterialJson(const AcquisitionSettings::Material& m) {
  return {{"name", m.name},
          {"velocity_m_per_s", m.velocity_m_per_s},
          {"density_kg_per_m3", m.density_kg_per_m3}};
}

AcquisitionSettings::Material MaterialOf(const nlohmann::json& j) {
  AcquisitionSettings::Material m;
  m.name = j.value("name", m.name);
  m.velocity_m_per_s = j.value("velocity_m_per_s", m.velocity_m_per_s);
  m.density_kg_per_m3 = j.value("density_kg_per_m3", m.density_kg_per_m3);
  return m;
}

}  // namespace

std::string EncodeAcquisitionSettings(const AcquisitionSettings& s) {
  const nlohmann::json json = {
      {"mode", s.mode},
      {"transmitter", s.transmitter},
      {"probe",
       {{"frequency_mhz", s.frequency_mhz},
        {"element_diameter_mm", s.element_diameter_mm},
        {"bandwidth", s.bandwidth}}},
      {"water_path_tx_mm", s.water_path_tx_mm},
      {"water_path_rx_mm", s.water_path_rx_mm},
      {"water", MaterialJson(s.water)},
      {"wall",
       {{"material", MaterialJson(s.wall_material)},
        {"thickness_mm", s.wall_thickness_mm}}},
      {"surface", s.surface},
      {"gain_db", s.gain_db},
      {"sample_rate_mhz", s.sample_rate_mhz},
      {"record_length_us", s.record_length_us},
      {"start_us", s.start_us},
      {"samples_per_record", s.samples_per_record},
      {"nominal_time_of_flight_us", s.nominal_time_of_flight_us},
      {"sampling_pitch_mm", s.sampling_pitch_mm},
      {"step_pitch_mm", s.step_pitch_mm},
      {"units",
       {{"samples", "counts"},
        {"bits", s.bits},
        {"full_scale_counts", s.full_scale_counts},
        {"time", "us"},
        {"length", "mm"},
        {"angle", "rad"}}}};
  return json.dump();
}

AcquisitionSettings DecodeAcquisitionSettings(std::string_view text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object())
    throw std::invalid_argument("acquisition settings: not a JSON object");
  const nlohmann::json empty = nlohmann::json::object();
  try {
    AcquisitionSettings s;
    s.mode = j.value("mode", s.mode);
    s.transmitter = j.value("transmitter", s.transmitter);
    const nlohmann::json& probe = j.contains("probe") ? j["probe"] : empty;
    s.frequency_mhz = probe.value("frequency_mhz", s.frequency_mhz);
    s.element_diameter_mm =
        probe.value("element_diameter_mm", s.element_diameter_mm);
    s.bandwidth = probe.value("bandwidth", s.bandwidth);
    s.water_path_tx_mm = j.value("water_path_tx_mm", s.water_path_tx_mm);
    s.water_path_rx_mm = j.value("water_path_rx_mm", s.water_path_rx_mm);
    if (j.contains("water")) s.water = MaterialOf(j["water"]);
    const nlohmann::json& wall = j.contains("wall") ? j["wall"] : empty;
    if (wall.contains("material"))
      s.wall_material = MaterialOf(wall["material"]);
    s.wall_thickness_mm = wall.value("thickness_mm", s.wall_thickness_mm);
    s.surface = j.value("surface", s.surface);
    s.gain_db = j.value("gain_db", s.gain_db);
    s.sample_rate_mhz = j.value("sample_rate_mhz", s.sample_rate_mhz);
    s.record_length_us = j.value("record_length_us", s.record_length_us);
    s.start_us = j.value("start_us", s.start_us);
    s.samples_per_record = j.value("samples_per_record", s.samples_per_record);
    s.nominal_time_of_flight_us =
        j.value("nominal_time_of_flight_us", s.nominal_time_of_flight_us);
    s.sampling_pitch_mm = j.value("sampling_pitch_mm", s.sampling_pitch_mm);
    s.step_pitch_mm = j.value("step_pitch_mm", s.step_pitch_mm);
    const nlohmann::json& units = j.contains("units") ? j["units"] : empty;
    s.bits = units.value("bits", s.bits);
    s.full_scale_counts = units.value("full_scale_counts", s.full_scale_counts);
    return s;
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("acquisition settings: ") +
                                e.what());
  }
}

}  // namespace utcell::storage
