#include "storage/acquisition_settings.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

namespace utcell::storage {
namespace {

AcquisitionSettings Paper() {
  AcquisitionSettings s;
  s.frequency_mhz = 2.25;
  s.element_diameter_mm = 12.7;
  s.bandwidth = 0.6;
  s.water_path_tx_mm = 64.1;
  s.water_path_rx_mm = 64.1;
  s.water = {"water", 1480, 1000};
  s.wall_material = {"pmma", 2730, 1180};
  s.wall_thickness_mm = 12;
  s.surface = "x+";
  s.gain_db = 20;
  s.sample_rate_mhz = 50;
  s.record_length_us = 20;
  s.start_us = 83.06;
  s.samples_per_record = 1000;
  s.nominal_time_of_flight_us = 87.06;
  s.sampling_pitch_mm = 0.5;
  s.step_pitch_mm = 0.5;
  s.bits = 12;
  s.full_scale_counts = 2047;
  return s;
}

// The stored text has the members the A-scan's readers look for, where they
// look, and decodes to the settings it was made from.
TEST(AcquisitionSettings, EncodesTheStoredLayoutAndDecodesItBack) {
  const AcquisitionSettings s = Paper();
  const std::string text = EncodeAcquisitionSettings(s);
  const nlohmann::json j = nlohmann::json::parse(text);
  EXPECT_EQ(j["probe"]["frequency_mhz"], 2.25);
  EXPECT_EQ(j["wall"]["material"]["name"], "pmma");
  EXPECT_EQ(j["wall"]["thickness_mm"], 12.0);
  EXPECT_EQ(j["units"]["full_scale_counts"], 2047);
  EXPECT_EQ(j["units"]["time"], "us");
  EXPECT_EQ(j["start_us"], 83.06);
  const AcquisitionSettings d = DecodeAcquisitionSettings(text);
  EXPECT_EQ(d.frequency_mhz, s.frequency_mhz);
  EXPECT_EQ(d.water_path_rx_mm, s.water_path_rx_mm);
  EXPECT_EQ(d.wall_material.velocity_m_per_s, 2730);
  EXPECT_EQ(d.surface, "x+");
  EXPECT_EQ(d.samples_per_record, 1000);
  EXPECT_EQ(d.step_pitch_mm, 0.5);
  EXPECT_EQ(d.bits, 12);
  EXPECT_EQ(EncodeAcquisitionSettings(d), text);
}

// A scan stored before the pitches were recorded decodes with them 0; what
// is not settings is refused.
TEST(AcquisitionSettings, OlderScansDecodeAndWrongTextIsRefused) {
  nlohmann::json j = nlohmann::json::parse(EncodeAcquisitionSettings(Paper()));
  j.erase("sampling_pitch_mm");
  j.erase("step_pitch_mm");
  const AcquisitionSettings d = DecodeAcquisitionSettings(j.dump());
  EXPECT_EQ(d.sampling_pitch_mm, 0);
  EXPECT_EQ(d.step_pitch_mm, 0);
  EXPECT_EQ(d.sample_rate_mhz, 50);
  EXPECT_THROW(DecodeAcquisitionSettings("[1, 2]"), std::invalid_argument);
  EXPECT_THROW(DecodeAcquisitionSettings("not json"), std::invalid_argument);
  j["probe"] = 3;
  EXPECT_THROW(DecodeAcquisitionSettings(j.dump()), std::invalid_argument);
  j.erase("probe");
  j["gain_db"] = "loud";
  EXPECT_THROW(DecodeAcquisitionSettings(j.dump()), std::invalid_argument);
}

}  // namespace
}  // namespace utcell::storage
