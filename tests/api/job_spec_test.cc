#include "api/job_spec.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace utcell::api {
namespace {

nlohmann::json PaperScan() {
  return nlohmann::json::parse(R"({
    "part_id": "p1", "mode": "through_transmission",
    "scan": {"surface": "x+", "region_mm": {"u": [150, 350], "v": [150, 250]},
             "pattern": "zigzag", "scan_axis": "u",
             "step_pitch_mm": 0.5, "sampling_pitch_mm": 0.5,
             "speed_mm_per_s": 50},
    "cell": {"preset": "dual_staubli", "master_tool": "extension_arm"},
    "ultrasound": {"probe": {"frequency_mhz": 2.25,
                             "element_diameter_mm": 12.7, "bandwidth": 0.6},
                   "water_path_mm": "optimal", "gain_db": 20,
                   "sample_rate_mhz": 50, "record_length_us": 20},
    "emulation": {"clock": "fast", "seed": 1}})");
}

std::vector<std::string> Pointers(const Validator& v) {
  std::vector<std::string> out;
  for (const auto& e : v.errors()) out.push_back(e.pointer);
  return out;
}

TEST(JobSpec, DecodesThePapersScanWithItsDefaults) {
  const nlohmann::json request = PaperScan();
  Validator v(request);
  ScanJobSpec spec;
  ASSERT_TRUE(DecodeJobSpec(v, spec)) << v.errors()[0].pointer;
  EXPECT_EQ(spec.part_id, "p1");
  EXPECT_EQ(spec.scan.surface, "x+");
  ASSERT_TRUE(spec.scan.raster.region_mm);
  EXPECT_EQ(spec.scan.raster.region_mm->u_min_mm, 150);
  EXPECT_EQ(spec.scan.raster.region_mm->v_max_mm, 250);
  EXPECT_EQ(spec.scan.raster.step_pitch_mm, 0.5);
  EXPECT_EQ(spec.scan.raster.lead_in_mm, 0);
  EXPECT_TRUE(spec.scan.x_axis_constraint);
  EXPECT_EQ(spec.cell.master_tool, cell::MasterTool::kExtensionArm);
  EXPECT_FALSE(spec.ultrasound.water_path_mm);  // "optimal"
  EXPECT_EQ(spec.ultrasound.digitizer.record_length_us, 20);
  EXPECT_EQ(spec.emulation.options.seed, 1u);
  EXPECT_FALSE(spec.emulation.options.noise_db);
  EXPECT_FALSE(spec.imaging.gate.start_us);
  EXPECT_EQ(spec.imaging.threshold_db, 1.5);
  EXPECT_EQ(spec.imaging.min_area_mm2, 2.0);
}

// The canonical spec names every member with its value, defaults included,
// and decodes to the same spec: what GET /jobs/{id} shows is what ran.
TEST(JobSpec, TheCanonicalSpecFillsInTheDefaultsAndDecodesToItself) {
  const nlohmann::json minimal = nlohmann::json::parse(R"({
    "part_id": "p1", "mode": "through_transmission",
    "scan": {"surface": "top", "step_pitch_mm": 2, "sampling_pitch_mm": 1}})");
  Validator v(minimal);
  ScanJobSpec spec;
  ASSERT_TRUE(DecodeJobSpec(v, spec));
  const nlohmann::json canonical = EncodeJobSpec(spec);
  EXPECT_EQ(canonical["scan"]["pattern"], "zigzag");
  EXPECT_EQ(canonical["scan"]["scan_axis"], "u");
  EXPECT_EQ(canonical["scan"]["speed_mm_per_s"], 50.0);
  EXPECT_FALSE(canonical["scan"].contains("region_mm"));  // the whole surface
  EXPECT_EQ(canonical["cell"]["preset"], "dual_staubli");
  EXPECT_EQ(canonical["cell"]["master_tool"], "extension_arm");
  EXPECT_EQ(canonical["ultrasound"]["water_path_mm"], "optimal");
  EXPECT_EQ(canonical["ultrasound"]["probe"]["frequency_mhz"], 2.25);
  EXPECT_EQ(canonical["ultrasound"]["gain_db"], 20.0);
  EXPECT_EQ(canonical["ultrasound"]["sample_rate_mhz"], 50.0);
  EXPECT_EQ(canonical["emulation"]["seed"], 1);
  EXPECT_EQ(canonical["emulation"]["clock"], "fast");
  EXPECT_EQ(canonical["imaging"]["threshold_db"], 1.5);
  EXPECT_EQ(canonical["imaging"]["gate"], nlohmann::json::object());
  Validator again(canonical);
  ScanJobSpec decoded;
  ASSERT_TRUE(DecodeJobSpec(again, decoded));
  EXPECT_EQ(EncodeJobSpec(decoded), canonical);

  const nlohmann::json full = PaperScan();
  Validator w(full);
  ScanJobSpec paper;
  ASSERT_TRUE(DecodeJobSpec(w, paper));
  const nlohmann::json paper_canonical = EncodeJobSpec(paper);
  EXPECT_EQ(paper_canonical["scan"]["region_mm"]["u"],
            nlohmann::json::array({150.0, 350.0}));
  EXPECT_EQ(DecodeStoredSpec<ScanJobSpec>(paper_canonical)
                .scan.raster.region_mm->v_min_mm,
            150.0);
}

TEST(JobSpec, MapsEveryEmulationField) {
  nlohmann::json request = PaperScan();
  request["emulation"] = nlohmann::json::parse(R"({
      "clock": "realtime", "seed": 9, "sync_offset_ms": 2, "sync_jitter_ms": 0.5,
      "position_noise_mm": 0.1, "missed_trigger_rate": 0.01,
      "gain_drift_db": -1, "controller_stop_at_point": 7, "noise_db": -60})");
  const hw::EmulationOptions o =
      DecodeStoredSpec<ScanJobSpec>(request).emulation.options;
  EXPECT_EQ(o.clock, hw::ClockKind::kRealtime);
  EXPECT_EQ(o.seed, 9u);
  EXPECT_EQ(o.sync_offset_ms, 2.0);
  EXPECT_EQ(o.sync_jitter_ms, 0.5);
  EXPECT_EQ(o.position_noise_mm, 0.1);
  EXPECT_EQ(o.missed_trigger_rate, 0.01);
  EXPECT_EQ(o.gain_drift_db, -1.0);
  EXPECT_EQ(o.controller_stop_at_point, 7);
  EXPECT_EQ(o.noise_db, -60.0);
  request.erase("emulation");
  const hw::EmulationOptions d =
      DecodeStoredSpec<ScanJobSpec>(request).emulation.options;
  EXPECT_EQ(d.clock, hw::ClockKind::kFast);
  EXPECT_EQ(d.seed, 1u);
  EXPECT_FALSE(d.controller_stop_at_point);
  EXPECT_FALSE(d.noise_db);
}

TEST(JobSpec, EveryProblemIsNamedByItsPointer) {
  nlohmann::json request = PaperScan();
  request["scan"]["step_pitch_mm"] = -1;
  request["scan"]["patern"] = "zigzag";
  request["scan"].erase("sampling_pitch_mm");
  request["scan"]["region_mm"]["u"] = {350, 150};
  request["cell"]["master_tool"] = "gripper";
  request["ultrasound"]["water_path_mm"] = "far";
  request["ultrasound"]["probe"]["frequency_mhz"] = 500;
  request["emulation"]["seed"] = 1.5;
  request["emulation"]["controller_stop_at_point"] = 1e12;
  request["imaging"] = {{"gate", {{"length_us", 0}}}, {"threshold_db", "x"}};
  request["colour"] = "red";
  Validator v(request);
  ScanJobSpec spec;
  EXPECT_FALSE(DecodeJobSpec(v, spec));
  EXPECT_THAT(
      Pointers(v),
      ::testing::UnorderedElementsAre(
          "/colour", "/scan/patern", "/scan/step_pitch_mm",
          "/scan/sampling_pitch_mm", "/scan/region_mm/u", "/cell/master_tool",
          "/ultrasound/water_path_mm", "/ultrasound/probe/frequency_mhz",
          "/emulation/seed", "/emulation/controller_stop_at_point",
          "/imaging/gate/length_us", "/imaging/threshold_db"));
  // What failed keeps its default; what decoded is kept.
  EXPECT_EQ(spec.scan.raster.step_pitch_mm,
            planning::RasterSpec{}.step_pitch_mm);
  EXPECT_EQ(spec.scan.surface, "x+");
  EXPECT_THROW(DecodeStoredSpec<ScanJobSpec>(request), std::invalid_argument);
}

// A spec names its part and its own mode, and asks the digitizer for what
// it can do.
TEST(JobSpec, ThePartTheModeAndTheDigitizerAreChecked) {
  nlohmann::json request = PaperScan();
  request["part_id"] = "";
  request["ultrasound"]["sample_rate_mhz"] = 0.5;  // below 1 MHz
  Validator v(request);
  ScanJobSpec spec;
  EXPECT_FALSE(DecodeJobSpec(v, spec));
  EXPECT_THAT(Pointers(v), ::testing::UnorderedElementsAre(
                               "/part_id", "/ultrasound/sample_rate_mhz"));
  // A plan's stored spec is not a scan's.
  request = PaperScan();
  request["mode"] = "plan";
  Validator w(request);
  EXPECT_FALSE(DecodeJobSpec(w, spec));
  EXPECT_THAT(Pointers(w), ::testing::ElementsAre("/mode"));
}

TEST(JobSpec, APlanValidatesAScansEmulationAndImagingButKeepsNeither) {
  nlohmann::json request = PaperScan();
  request["mode"] = "plan";
  Validator v(request);
  PlanJobSpec plan;
  EXPECT_TRUE(DecodeJobSpec(v, plan));
  EXPECT_FALSE(EncodeJobSpec(plan).contains("emulation"));
  request["imaging"] = {{"threshold_db", 2}};
  Validator u(request);
  EXPECT_TRUE(DecodeJobSpec(u, plan));
  EXPECT_FALSE(EncodeJobSpec(plan).contains("imaging"));
  request["emulation"]["clock"] = "slow";
  request["imaging"] = {{"colour", "red"}};
  Validator w(request);
  EXPECT_FALSE(DecodeJobSpec(w, plan));
  EXPECT_THAT(Pointers(w), ::testing::UnorderedElementsAre("/emulation/clock",
                                                           "/imaging/colour"));
}

// The OpenAPI schemas come from the same tables: every member the decoder
// takes is a property, with its bounds, and the required ones are listed.
TEST(JobSpec, SchemasComeFromTheDecodersTables) {
  const nlohmann::json schemas = JobSpecSchemas();
  const nlohmann::json& scan = schemas.at("ScanSpec");
  EXPECT_EQ(scan["additionalProperties"], false);
  EXPECT_EQ(scan["required"], nlohmann::json::array({"surface", "step_pitch_mm",
                                                     "sampling_pitch_mm"}));
  EXPECT_EQ(scan["properties"]["step_pitch_mm"]["exclusiveMinimum"], 0.0);
  EXPECT_EQ(scan["properties"]["step_pitch_mm"]["x-unit"], "mm");
  EXPECT_EQ(scan["properties"]["speed_mm_per_s"]["default"], 50.0);
  EXPECT_EQ(scan["properties"]["pattern"]["default"], "zigzag");
  const nlohmann::json& us = schemas.at("UltrasoundSpec");
  EXPECT_EQ(us["properties"]["water_path_mm"]["default"], "optimal");
  EXPECT_EQ(us["properties"]["probe"]["properties"]["frequency_mhz"]["maximum"],
            50.0);
  const nlohmann::json& job = schemas.at("ScanJobSpec");
  for (const char* block : {"mode", "part_id", "scan", "cell", "ultrasound",
                            "emulation", "imaging"})
    EXPECT_TRUE(job["properties"].contains(block)) << block;
  // A member the schema lists is one the decoder takes, and one it does not
  // list is refused.
  nlohmann::json request = PaperScan();
  for (const auto& [name, unused] : us["properties"].items())
    EXPECT_TRUE(request["ultrasound"].contains(name)) << name;
  request["ultrasound"]["gain"] = 3;
  Validator v(request);
  ScanJobSpec spec;
  EXPECT_FALSE(DecodeJobSpec(v, spec));
}

// "motion" (issue 28): optional, in the canonical spec only when given;
// its members named by their pointers when wrong.
TEST(JobSpec, AScanMayTakeUploadedProgramsAsItsMotion) {
  nlohmann::json request = PaperScan();
  EXPECT_FALSE(
      EncodeJobSpec(DecodeStoredSpec<ScanJobSpec>(request)).contains("motion"));
  request["motion"] = {{"type", "val3"}, {"program_id", "abc"}};
  const ScanJobSpec spec = DecodeStoredSpec<ScanJobSpec>(request);
  EXPECT_EQ(spec.motion_program_id, "abc");
  EXPECT_EQ(EncodeJobSpec(spec)["motion"], request["motion"]);
  for (const auto& [motion, pointer] :
       std::vector<std::pair<nlohmann::json, std::string>>{
           {{{"type", "movel"}, {"program_id", "abc"}}, "/motion/type"},
           {{{"program_id", "abc"}}, "/motion/type"},
           {{{"type", "val3"}}, "/motion/program_id"},
           {{{"type", "val3"}, {"program_id", ""}}, "/motion/program_id"},
           {{{"type", "val3"}, {"program_id", 3}}, "/motion/program_id"},
           {{{"type", "val3"}, {"program_id", "a"}, {"speed", 1}},
            "/motion/speed"},
           {"val3", "/motion"}}) {
    request["motion"] = motion;
    Validator v(request);
    ScanJobSpec decoded;
    EXPECT_FALSE(DecodeJobSpec(v, decoded)) << motion;
    EXPECT_THAT(Pointers(v), ::testing::ElementsAre(pointer)) << motion;
  }
  // A plan takes no motion.
  request["mode"] = "plan";
  request["motion"] = {{"type", "val3"}, {"program_id", "abc"}};
  Validator v(request);
  PlanJobSpec plan;
  EXPECT_FALSE(DecodeJobSpec(v, plan));
  EXPECT_THAT(Pointers(v), ::testing::ElementsAre("/motion"));
}

}  // namespace
}  // namespace utcell::api
