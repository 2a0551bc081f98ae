#include "api/nde_export.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "hw/acquisition.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/scan_repository.h"
#include "tests/storage/temp_dir.h"

namespace utcell::api {
namespace {

constexpr int kSamples = 6;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Reads a whole dataset of `path` as `memory_type` values.
template <typename T>
std::vector<T> ReadAll(const std::filesystem::path& file, const char* path,
                       hid_t memory_type, std::vector<hsize_t>* dims) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  EXPECT_GE(f, 0);
  const hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  EXPECT_GE(d, 0) << path;
  const hid_t s = H5Dget_space(d);
  dims->assign(static_cast<std::size_t>(H5Sget_simple_extent_ndims(s)), 0);
  H5Sget_simple_extent_dims(s, dims->data(), nullptr);
  hsize_t n = 1;
  for (hsize_t k : *dims) n *= k;
  std::vector<T> out(n);
  EXPECT_GE(H5Dread(d, memory_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
            0);
  H5Sclose(s);
  H5Dclose(d);
  H5Fclose(f);
  return out;
}

std::string ReadString(const std::filesystem::path& file, const char* path) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, path, H5P_DEFAULT);
  const hid_t t = H5Dget_type(d);
  char* text = nullptr;
  EXPECT_GE(H5Dread(d, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, &text), 0);
  std::string out = text ? text : "";
  H5free_memory(text);
  H5Tclose(t);
  H5Dclose(d);
  H5Fclose(f);
  return out;
}

TEST(NdeNodeOf, TheNearestNodeEachCoordinateRoundedHalfUp) {
  const NdeGrid g{.u0_mm = 10,
                  .v0_mm = 20,
                  .pitch_u_mm = 1,
                  .pitch_v_mm = 2,
                  .width = 4,
                  .height = 3};
  EXPECT_EQ(NdeNodeOf(g, 10, 20), (std::pair<int, int>{0, 0}));
  EXPECT_EQ(NdeNodeOf(g, 11.49, 22.9), (std::pair<int, int>{1, 1}));
  EXPECT_EQ(NdeNodeOf(g, 11.5, 23.0), (std::pair<int, int>{2, 2}));
  EXPECT_EQ(NdeNodeOf(g, 9.4, 20), std::nullopt);   // before u0 − pitch/2
  EXPECT_EQ(NdeNodeOf(g, 13.6, 20), std::nullopt);  // past the last node
  EXPECT_EQ(NdeNodeOf(g, kNaN, 20), std::nullopt);
}

TEST(NdeNodeOf, APeriodicVWrapsOntoTheGrid) {
  // A tube of circumference 8 mm at 2 mm: nodes at v = 0, 2, 4, 6.
  const NdeGrid g{.pitch_u_mm = 1,
                  .pitch_v_mm = 2,
                  .width = 2,
                  .height = 4,
                  .v_period_mm = 8};
  EXPECT_EQ(NdeNodeOf(g, 0, 8.2), (std::pair<int, int>{0, 0}));
  EXPECT_EQ(NdeNodeOf(g, 0, -0.9), (std::pair<int, int>{0, 0}));
  EXPECT_EQ(NdeNodeOf(g, 0, -1.1), (std::pair<int, int>{0, 3}));
  EXPECT_EQ(NdeNodeOf(g, 1, 13.9), (std::pair<int, int>{1, 3}));
}

/// A stored scan of 3 × 2 nodes at 1 mm: record i at node (i % 3, i / 3)
/// with a small offset, but node (2, 1) gets no record with an A-scan (a
/// missed trigger there), node (1, 0) gets a second, nearer record, and one
/// record lies off the grid.
class NdeExportTest : public ::testing::Test {
 protected:
  NdeExportTest() : jobs_(db_), scans_(db_) {
    job_ =
        jobs_.Insert({.mode = "through_transmission", .request_json = "{}"}).id;
    struct At {
      double u, v;
      std::uint32_t flags;
    };
    const std::vector<At> at = {
        {0.1, 0.0, 0},                         // 0 → (0, 0)
        {1.3, 0.0, 0},                         // 1 → (1, 0), then beaten
        {2.0, -0.2, hw::kRecordSaturated},     // 2 → (2, 0)
        {0.0, 1.0, hw::kRecordNoSignal},       // 3 → (0, 1)
        {1.0, 1.4, 0},                         // 4 → (1, 1)
        {2.0, 1.0, hw::kRecordMissedTrigger},  // 5 → (2, 1), no A-scan
        {0.95, 0.05, 0},                       // 6 → (1, 0), nearer than 1
        {9.0, 0.0, 0},                         // 7 off the grid
    };
    std::vector<storage::ScanRecord> records;
    std::vector<std::int16_t> samples;
    for (std::size_t i = 0; i < at.size(); ++i) {
      storage::ScanRecord r;
      r.u_mm = at[i].u;
      r.v_mm = at[i].v;
      r.flags = at[i].flags;
      records.push_back(r);
      for (int j = 0; j < kSamples; ++j)
        samples.push_back(static_cast<std::int16_t>(100 * i + j - 3));
    }
    scans_.Create(job_, "{}", kSamples, 8,
                  storage::SampleCompression::kBitpack);
    // Two chunks, so that the passes cross a chunk's end.
    scans_.AppendChunk(job_, 0, std::span(records).first(5),
                       std::span(samples).first(5 * kSamples));
    scans_.AppendChunk(job_, 5, std::span(records).subspan(5),
                       std::span(samples).subspan(5 * kSamples));
    content_.grid = {.u0_mm = 0,
                     .v0_mm = 0,
                     .pitch_u_mm = 1,
                     .pitch_v_mm = 1,
                     .width = 3,
                     .height = 2};
    content_.properties_json = R"({"p": 1})";
    content_.setup_json = R"({"s": "é"})";
    NdeGateCscans gate{.name = "Gate A"};
    for (int k = 0; k < 6; ++k) {  // row-major by v
      gate.peak_percent.push_back(k == 5 ? kNaN : 10.0 * k);
      gate.time_s.push_back(k == 5 ? kNaN : 1e-6 * k);
    }
    content_.gates.push_back(gate);
    content_.private_attributes = {{"job_id", job_}, {"v_period_mm", 0.0}};
  }

  storage::Database db_ = storage::OpenAndMigrate(":memory:");
  storage::JobRepository jobs_;
  storage::ScanRepository scans_;
  std::string job_;
  NdeContent content_;
  storage::testing::TempDir dir_;
};

TEST_F(NdeExportTest, EachNodeHoldsItsNearestRecordsAscan) {
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  const NdeExportStats stats = WriteNdeFile(path, content_, scans_, job_);
  EXPECT_EQ(stats.records, 8);
  EXPECT_EQ(stats.records_outside, 1);
  EXPECT_EQ(stats.cells_with_ascan, 5);
  EXPECT_NEAR(stats.max_offset_u_mm, 0.3, 1e-12);
  EXPECT_NEAR(stats.max_offset_v_mm, 0.4, 1e-12);

  std::vector<hsize_t> dims;
  const auto a =
      ReadAll<std::int16_t>(path, "/Public/Groups/0/Datasets/0-AScanAmplitude",
                            H5T_NATIVE_INT16, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{3, 2, kSamples}));
  // Node (c, r) → the record it holds; -1: none.
  const int held[3][2] = {{0, 3}, {6, 4}, {2, -1}};
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 2; ++r) {
      for (int j = 0; j < kSamples; ++j) {
        const int want = held[c][r] < 0 ? 0 : 100 * held[c][r] + j - 3;
        EXPECT_EQ(a[(c * 2 + r) * kSamples + j], want)
            << "node " << c << "," << r << " sample " << j;
      }
    }
  }
  const auto records = ReadAll<std::int64_t>(
      path, "/Private/utcell/NodeRecords", H5T_NATIVE_INT64, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{3, 2}));
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 2; ++r) EXPECT_EQ(records[c * 2 + r], held[c][r]);
  }
}

TEST_F(NdeExportTest, LinesAlongVGiveTheSameAscans) {
  content_.grid.lines_along_u = false;
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  WriteNdeFile(path, content_, scans_, job_);
  std::vector<hsize_t> dims;
  const auto a =
      ReadAll<std::int16_t>(path, "/Public/Groups/0/Datasets/0-AScanAmplitude",
                            H5T_NATIVE_INT16, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{3, 2, kSamples}));
  EXPECT_EQ(a[(1 * 2 + 0) * kSamples], 100 * 6 - 3);  // record 6 at (1, 0)
  EXPECT_EQ(a[(2 * 2 + 1) * kSamples], 0);            // nothing at (2, 1)
  EXPECT_EQ(a[(0 * 2 + 1) * kSamples + 5], 100 * 3 + 2);
}

TEST(NdeExport, LinesVisitedInTurnAreAllWrittenWhole) {
  // 12 lines of 2 nodes, the first node of every line before the second of
  // any: more lines open at once than the writer gathers, so the oldest are
  // written half full and their second A-scans one at a time.
  storage::Database db = storage::OpenAndMigrate(":memory:");
  storage::JobRepository jobs(db);
  storage::ScanRepository scans(db);
  const std::string job =
      jobs.Insert({.mode = "through_transmission", .request_json = "{}"}).id;
  constexpr int kLines = 12;
  std::vector<storage::ScanRecord> records;
  std::vector<std::int16_t> samples;
  for (int i = 0; i < 2 * kLines; ++i) {
    storage::ScanRecord r;
    r.u_mm = i / kLines;
    r.v_mm = i % kLines;
    records.push_back(r);
    for (int j = 0; j < kSamples; ++j)
      samples.push_back(static_cast<std::int16_t>(10 * i + j + 1));
  }
  scans.Create(job, "{}", kSamples, 2 * kLines,
               storage::SampleCompression::kNone);
  scans.AppendChunk(job, 0, records, samples);
  NdeContent content;
  content.grid = {
      .pitch_u_mm = 1, .pitch_v_mm = 1, .width = 2, .height = kLines};
  storage::testing::TempDir dir;
  const auto path = std::filesystem::path(dir.File("x.nde"));
  WriteNdeFile(path, content, scans, job);
  std::vector<hsize_t> dims;
  const auto a =
      ReadAll<std::int16_t>(path, "/Public/Groups/0/Datasets/0-AScanAmplitude",
                            H5T_NATIVE_INT16, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{2, kLines, kSamples}));
  for (int i = 0; i < 2 * kLines; ++i) {
    const int c = i / kLines, r = i % kLines;
    for (int j = 0; j < kSamples; ++j)
      ASSERT_EQ(a[(c * kLines + r) * kSamples + j], 10 * i + j + 1) << i;
  }
}

TEST_F(NdeExportTest, TheStatusFlagsCellsWithoutAnAscanNotInventsThem) {
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  WriteNdeFile(path, content_, scans_, job_);
  std::vector<hsize_t> dims;
  const auto status = ReadAll<std::uint8_t>(
      path, "/Public/Groups/0/Datasets/1-AScanStatus", H5T_NATIVE_UINT8, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{3, 2}));
  EXPECT_EQ(status[0 * 2 + 0], kNdeHasData);
  EXPECT_EQ(status[0 * 2 + 1], kNdeHasData | kNdeNoSignal);
  EXPECT_EQ(status[1 * 2 + 0], kNdeHasData);
  EXPECT_EQ(status[1 * 2 + 1], kNdeHasData);
  EXPECT_EQ(status[2 * 2 + 0], kNdeHasData | kNdeSaturated);
  EXPECT_EQ(status[2 * 2 + 1], kNdeNoSynchro);  // a missed trigger only
}

TEST_F(NdeExportTest, TheExactPositionsAndNodesOfEveryRecordAreKept) {
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  WriteNdeFile(path, content_, scans_, job_);
  std::vector<hsize_t> dims;
  const auto uv = ReadAll<double>(path, "/Private/utcell/RecordPositions",
                                  H5T_NATIVE_DOUBLE, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{8, 2}));
  EXPECT_EQ(uv[2 * 1], 1.3);
  EXPECT_EQ(uv[2 * 2 + 1], -0.2);
  EXPECT_EQ(uv[2 * 7], 9.0);
  const auto nodes = ReadAll<std::int32_t>(path, "/Private/utcell/RecordNodes",
                                           H5T_NATIVE_INT32, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{8, 2}));
  const int want[8][2] = {{0, 0}, {1, 0}, {2, 0}, {0, 1},
                          {1, 1}, {2, 1}, {1, 0}, {-1, -1}};
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(nodes[2 * i], want[i][0]) << i;
    EXPECT_EQ(nodes[2 * i + 1], want[i][1]) << i;
  }
}

TEST_F(NdeExportTest, TheCscansAreTheGridsTransposedToUThenV) {
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  WriteNdeFile(path, content_, scans_, job_);
  std::vector<hsize_t> dims;
  const auto peak = ReadAll<double>(
      path, "/Public/Groups/0/Datasets/2-CScanPeak", H5T_NATIVE_DOUBLE, &dims);
  ASSERT_EQ(dims, (std::vector<hsize_t>{3, 2}));
  const auto time = ReadAll<double>(
      path, "/Public/Groups/0/Datasets/3-CScanTime", H5T_NATIVE_DOUBLE, &dims);
  for (int c = 0; c < 3; ++c) {
    for (int r = 0; r < 2; ++r) {
      const int k = r * 3 + c;  // the input's index
      if (k == 5) {
        EXPECT_TRUE(std::isnan(peak[c * 2 + r]));
        EXPECT_TRUE(std::isnan(time[c * 2 + r]));
      } else {
        EXPECT_EQ(peak[c * 2 + r], 10.0 * k);
        EXPECT_EQ(time[c * 2 + r], 1e-6 * k);
      }
    }
  }
}

TEST_F(NdeExportTest, PropertiesAndSetupAreStoredAsTheirText) {
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  WriteNdeFile(path, content_, scans_, job_);
  EXPECT_EQ(ReadString(path, "/Properties"), content_.properties_json);
  EXPECT_EQ(ReadString(path, "/Public/Setup"), content_.setup_json);
}

TEST_F(NdeExportTest, TheBoundIsAboveTheFileWritten) {
  const auto path = std::filesystem::path(dir_.File("x.nde"));
  WriteNdeFile(path, content_, scans_, job_);
  const auto info = scans_.Info(job_);
  ASSERT_TRUE(info);
  EXPECT_GE(NdeFileBoundBytes(content_, *info),
            std::filesystem::file_size(path));
}

TEST_F(NdeExportTest, CscansOfAnotherSizeAreRefused) {
  content_.gates[0].time_s.pop_back();
  EXPECT_THROW(WriteNdeFile(std::filesystem::path(dir_.File("x.nde")), content_,
                            scans_, job_),
               std::invalid_argument);
}

TEST_F(NdeExportTest, AFileThatCannotBeCreatedIsAnHdf5Error) {
  try {
    WriteNdeFile(dir_.File("no/such/x.nde"), content_, scans_, job_);
    FAIL() << "no error";
  } catch (const NdeWriteError& e) {
    EXPECT_FALSE(e.disk_full()) << e.what();
  }
}

NdeScanDescription Described(const char* shape) {
  NdeScanDescription d;
  d.settings.mode = "through_transmission";
  d.settings.frequency_mhz = 2.25;
  d.settings.element_diameter_mm = 12.7;
  d.settings.sample_rate_mhz = 50;
  d.settings.start_us = 80;
  d.settings.samples_per_record = 1000;
  d.settings.gain_db = 20;
  d.settings.water_path_tx_mm = 61;
  d.settings.water_path_rx_mm = 73;
  d.settings.wall_thickness_mm = 12;
  d.settings.wall_material = {"pmma", 2730, 1190};
  d.shape = nlohmann::json::parse(shape);
  d.grid = {.u0_mm = 150,
            .v0_mm = 100,
            .pitch_u_mm = 0.5,
            .pitch_v_mm = 0.25,
            .width = 401,
            .height = 201};
  d.gate_start_us = 85;
  d.gate_length_us = 4;
  d.gate_threshold_percent_fsh = 5;
  d.trigger_rate_hz = 100;
  return d;
}

TEST(NdeSetupJson, ThroughTransmissionIsAPitchCatchInSiUnits) {
  const nlohmann::json s =
      NdeSetupJson(Described(R"({"type": "plate", "length_mm": 300,
                                 "width_mm": 200, "thickness_mm": 12})"));
  EXPECT_EQ(s["version"], "4.3.0");
  const nlohmann::json& process = s["groups"][0]["processes"][0];
  const nlohmann::json& ut = process["ultrasonicConventional"];
  EXPECT_EQ(ut["pitchCatch"]["pulserProbeId"], 0);
  EXPECT_EQ(ut["pitchCatch"]["receiverProbeId"], 1);
  EXPECT_EQ(ut["digitizingFrequency"], 50e6);
  EXPECT_EQ(ut["gain"], 20.0);
  EXPECT_EQ(ut["velocity"], 2730.0);
  EXPECT_DOUBLE_EQ(ut["beams"][0]["ascanStart"].get<double>(), 80e-6);
  EXPECT_DOUBLE_EQ(ut["beams"][0]["ascanLength"].get<double>(), 20e-6);
  const nlohmann::json& dims = s["groups"][0]["datasets"][0]["dimensions"];
  EXPECT_EQ(dims[0]["axis"], "UCoordinate");
  EXPECT_DOUBLE_EQ(dims[0]["offset"].get<double>(), 0.150);
  EXPECT_DOUBLE_EQ(dims[0]["resolution"].get<double>(), 0.5e-3);
  EXPECT_EQ(dims[0]["quantity"], 401);
  EXPECT_EQ(dims[1]["quantity"], 201);
  EXPECT_DOUBLE_EQ(dims[2]["resolution"].get<double>(), 2e-8);
  EXPECT_EQ(dims[2]["quantity"], 1000);
  ASSERT_EQ(s["probes"].size(), 2u);
  EXPECT_EQ(s["probes"][1]["conventionalRound"]["centralFrequency"], 2.25e6);
  EXPECT_DOUBLE_EQ(
      s["probes"][1]["conventionalRound"]["diameter"].get<double>(), 0.0127);
  EXPECT_DOUBLE_EQ(s["wedges"][1]["fluidColumn"]["nominalHeight"].get<double>(),
                   0.073);
  const nlohmann::json& plate = s["specimens"][0]["plateGeometry"];
  EXPECT_DOUBLE_EQ(plate["length"].get<double>(), 0.3);
  EXPECT_DOUBLE_EQ(plate["thickness"].get<double>(), 0.012);
  EXPECT_EQ(plate["material"]["longitudinalWave"]["nominalVelocity"], 2730.0);
  EXPECT_DOUBLE_EQ(plate["material"]["density"].get<double>(), 1.19);
}

TEST(NdeSetupJson, ATubeIsAPipeAndABoxWallAPlateOfThatWall) {
  const nlohmann::json tube =
      NdeSetupJson(Described(R"({"type": "tube", "outer_diameter_mm": 250,
                    "thickness_mm": 25, "length_mm": 1400})"));
  const nlohmann::json& pipe = tube["specimens"][0]["pipeGeometry"];
  EXPECT_DOUBLE_EQ(pipe["outerRadius"].get<double>(), 0.125);
  EXPECT_DOUBLE_EQ(pipe["length"].get<double>(), 1.4);
  EXPECT_EQ(pipe["surfaces"][0]["name"], "Outside");
  NdeScanDescription box =
      Described(R"({"type": "semi_enclosed_box", "length_mm": 520,
                    "width_mm": 500, "height_mm": 400, "thickness_mm": 12})");
  box.surface = "x+";
  const nlohmann::json box_setup = NdeSetupJson(box);
  const nlohmann::json& wall = box_setup["specimens"][0]["plateGeometry"];
  EXPECT_DOUBLE_EQ(wall["length"].get<double>(), 0.5);  // along y
  EXPECT_DOUBLE_EQ(wall["width"].get<double>(), 0.4);   // z
}

TEST(NdeSetupJson, AWeldScanIsOnePulseEchoProbeOnItsWedge) {
  NdeScanDescription d = Described(
      R"({"type": "tube", "outer_diameter_mm": 300, "u_orientation": "Around"})");
  d.settings.mode = "pulse_echo_weld";
  d.settings.wall_material = {"stainless_steel", 5790, 7900};
  d.weld = nlohmann::json::parse(R"({
      "refracted_angle_deg": 60, "wave": "shear",
      "beam_velocity_m_per_s": 3100,
      "material": {"shear_m_per_s": 3100},
      "wedge": {"angle_deg": 38.66, "velocity_m_per_s": 2330, "height_mm": 8,
                "exit_offset_mm": 6.4, "delay_us": 4.4},
      "bead": {"cap_width_mm": 24, "bevel_angle_deg": 30,
               "reinforcement_mm": 2, "haz_width_mm": 3}})");
  const nlohmann::json s = NdeSetupJson(d);
  const nlohmann::json& ut =
      s["groups"][0]["processes"][0]["ultrasonicConventional"];
  EXPECT_EQ(ut["pulseEcho"]["probeId"], 0);
  EXPECT_FALSE(ut.contains("pitchCatch"));
  EXPECT_EQ(ut["waveMode"], "TransversalVertical");
  EXPECT_EQ(ut["velocity"], 3100.0);
  EXPECT_DOUBLE_EQ(ut["wedgeDelay"].get<double>(), 8.8e-6);
  EXPECT_EQ(ut["beams"][0]["refractedAngle"], 60.0);
  ASSERT_EQ(s["probes"].size(), 1u);
  ASSERT_EQ(s["wedges"].size(), 1u);
  const nlohmann::json& wedge = s["wedges"][0]["angleBeamWedge"];
  EXPECT_DOUBLE_EQ(wedge["height"].get<double>(), 0.008);
  EXPECT_EQ(wedge["longitudinalVelocity"], 2330.0);
  EXPECT_EQ(wedge["mountingLocations"][0]["wedgeAngle"], 38.66);
  EXPECT_DOUBLE_EQ(wedge["mountingLocations"][0]["primaryOffset"].get<double>(),
                   -0.0064);
  const nlohmann::json& pipe = s["specimens"][0]["pipeGeometry"];
  EXPECT_DOUBLE_EQ(pipe["outerRadius"].get<double>(), 0.15);
  EXPECT_EQ(pipe["material"]["transversalVerticalWave"]["nominalVelocity"],
            3100.0);  // the wall material's, not cL / 2
  const nlohmann::json& weld = s["specimens"][0]["weldGeometry"];
  EXPECT_EQ(weld["weldAngle"], 30.0);
  EXPECT_EQ(weld["bevelShape"], "V");
  EXPECT_DOUBLE_EQ(weld["upperCap"]["width"].get<double>(), 0.024);
  EXPECT_DOUBLE_EQ(weld["upperCap"]["height"].get<double>(), 0.002);
  EXPECT_DOUBLE_EQ(weld["heatAffectedZoneWidth"].get<double>(), 0.003);
  EXPECT_EQ(s["dataMappings"][0]["discreteGrid"]["uCoordinateOrientation"],
            "Around");
  EXPECT_TRUE(NdeExportable("pulse_echo_weld"));
}

TEST(NdeSetupJson, AnotherScanKindIsRefusedByName) {
  NdeScanDescription d = Described(R"({"type": "plate"})");
  d.settings.mode = "pulse_echo";
  try {
    NdeSetupJson(d);
    FAIL() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pulse_echo"), std::string::npos);
  }
  EXPECT_FALSE(NdeExportable("plan"));
  EXPECT_TRUE(NdeExportable("through_transmission"));
}

TEST(NdePropertiesJson, NamesTheFormatVersionAndUt) {
  const nlohmann::json p = NdePropertiesJson("2026-01-02T03:04:05.000Z");
  EXPECT_EQ(p["file"]["formatVersion"], "4.3.0");
  EXPECT_EQ(p["file"]["creationDate"], "2026-01-02T03:04:05.000Z");
  EXPECT_EQ(p["methods"], nlohmann::json::array({"UT"}));
}

}  // namespace
}  // namespace utcell::api
