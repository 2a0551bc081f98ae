// The NDE export end to end on the real server: through-transmission scans of
// a plate, a box wall, a whole tube round and a mesh panel fetched as .nde over
// HTTP, then read back by tests/nde/check_nde.py (Debian's python3-h5py and
// python3-jsonschema): Setup and Properties valid against the format's 4.3.0
// schemas, the A-scans equal to the API's at the same (u, v) for a sample of
// records, the C-scans equal to cscan.json's grid. And the answers for a job
// that is not there yet, deleted, or not a scan.
#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <string>

#include "scan_requests.h"
#include "server_process.h"

#ifndef UTCELL_NDE_CHECKER
#error \
    "UTCELL_NDE_CHECKER (tests/nde/check_nde.py) is set by tests/CMakeLists.txt"
#endif

namespace utcell::testing {
namespace {

/// Fetches the export.nde of the completed job `id` into `dir` and runs the
/// checker on it against the server, with `flags`.
void FetchAndCheck(const TempDir& dir, ServerProcess& server,
                   HttpClient& client, const std::string& id,
                   const std::string& flags) {
  auto file = client.Get("/api/v1/jobs/" + id + "/export.nde");
  ASSERT_EQ(file.status, 200) << file.body;
  EXPECT_EQ(file.Header("content-type"), "application/x-hdf5");
  ASSERT_GE(file.body.size(), 8u);
  EXPECT_EQ(file.body.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
  const auto path = dir.path() / (id + ".nde");
  std::ofstream(path, std::ios::binary) << file.body;

  const std::string command =
      std::string(UTCELL_SYSTEM_PYTHON) + " " + UTCELL_NDE_CHECKER +
      " --file " + path.string() +
      " --server http://127.0.0.1:" + std::to_string(server.port()) +
      " --job " + id + " --samples 30" + flags;
  const int rc = std::system(command.c_str());
  EXPECT_EQ(rc, 0) << command;
}

/// Scans the part `made` (the answer of POST /api/v1/parts) with `job`,
/// fetches the job's export.nde into `dir` and runs the checker on it against
/// the server.
void ExportAndCheck(const TempDir& dir, ServerProcess& server,
                    HttpClient& client, const HttpResult& made,
                    nlohmann::json job) {
  ASSERT_EQ(made.status, 201) << made.body;
  job["part_id"] = made.Json()["id"];
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = submitted.Json()["id"];
  auto done = WaitForJob(client, id, IsTerminal, std::chrono::seconds(300));
  ASSERT_EQ(done["state"], "completed") << done.dump() << server.Log();
  FetchAndCheck(dir, server, client, id, "");
}

nlohmann::json PlateJob() {
  nlohmann::json job = RasterScanJob("", 130, 170, 80, 110, 1.0, 50, "fast");
  job["scan"]["surface"] = "top";
  return job;
}

const char* kPlate = R"({"name": "plate", "material": "pmma",
  "shape": {"type": "plate", "length_mm": 300, "width_mm": 200,
            "thickness_mm": 10},
  "defects": [{"type": "disc", "surface": "top", "center_mm": [150, 95],
               "diameter_mm": 8, "depth_mm": 0, "transmission": 0}]})";

TEST(NdeExportOverHttp, APlateScanReadsBackAsTheApiServesIt) {
  TempDir dir;
  ServerProcess server(dir.path() / "nde.db");
  HttpClient client(server.port());
  ExportAndCheck(dir, server, client,
                 client.Request("POST", "/api/v1/parts", kPlate), PlateJob());
}

TEST(NdeExportOverHttp, ABoxWallScanReadsBackAsTheApiServesIt) {
  TempDir dir;
  ServerProcess server(dir.path() / "nde.db");
  HttpClient client(server.port());
  const char* box = R"({"name": "box", "material": "pmma",
    "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
              "height_mm": 400, "thickness_mm": 12},
    "defects": [{"type": "disc", "surface": "x+", "center_mm": [165, 160],
                 "diameter_mm": 5, "depth_mm": 0, "transmission": 0}]})";
  ExportAndCheck(dir, server, client,
                 client.Request("POST", "/api/v1/parts", box),
                 RasterScanJob("", 150, 180, 150, 170, 1.0, 50, "fast"));
}

TEST(NdeExportOverHttp, AWholeTubeRoundReadsBackWithItsSeam) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "all-round tube scan: run by the release preset";
#endif
  TempDir dir;
  ServerProcess server(dir.path() / "nde.db");
  HttpClient client(server.port());
  const char* tube = R"({"name": "tube", "material": "gfrp",
    "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
              "length_mm": 1500, "open_ends": 1},
    "defects": [{"type": "flat_bottom_hole", "surface": "outer",
                 "center_mm": [1390, 100], "diameter_mm": 5, "depth_mm": 10}]})";
  nlohmann::json job =
      RasterScanJob("", 1380, 1400, 0, 3.14159265358979 * 250, 2.0, 50, "fast");
  job["scan"]["surface"] = "outer";
  job["ultrasound"]["gain_db"] = 32;
  ExportAndCheck(dir, server, client,
                 client.Request("POST", "/api/v1/parts", tube), job);
}

TEST(NdeExportOverHttp, AMeshPanelScanReadsBackAsTheApiServesIt) {
  TempDir dir;
  ServerProcess server(dir.path() / "nde.db");
  HttpClient client(server.port());
  std::ifstream in(UTCELL_PANEL_STL, std::ios::binary);
  const std::string stl((std::istreambuf_iterator<char>(in)),
                        std::istreambuf_iterator<char>());
  ASSERT_FALSE(stl.empty()) << UTCELL_PANEL_STL;
  const nlohmann::json job = {
      {"mode", "through_transmission"},
      {"scan",
       {{"surface", "mesh"},
        {"region_mm", {{"u", {-30, 30}}, {"v", {-20, 20}}}},
        {"step_pitch_mm", 1},
        {"sampling_pitch_mm", 1},
        {"speed_mm_per_s", 50}}},
      {"emulation", {{"clock", "fast"}, {"seed", 1}}}};
  ExportAndCheck(dir, server, client,
                 client.Request("POST",
                                "/api/v1/parts?name=panel&thickness_mm=5&"
                                "material=gfrp",
                                stl, "model/stl"),
                 job);
}

// A pulse-echo weld inspection (issue 31): one probe on its wedge, the
// (s, y) raster, the C-scans of each node's A-scan.
TEST(NdeExportOverHttp, AWeldInspectionReadsBackAsTheApiServesIt) {
  TempDir dir;
  ServerProcess server(dir.path() / "nde.db");
  HttpClient client(server.port());
  const nlohmann::json job = CircumferentialWeldInspection(
      WeldMeander(11, 24, 4), {{"wall_mm", 12},
                               {"material", "stainless_steel"},
                               {"defects",
                                {{{"id", "sdh"},
                                  {"type", "side_drilled_hole"},
                                  {"s_mm", 60},
                                  {"y_mm", -3},
                                  {"d_mm", 8},
                                  {"diameter_mm", 1.0}}}}});
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = submitted.Json()["id"];
  auto done = WaitForJob(client, id, IsTerminal, std::chrono::seconds(300));
  ASSERT_EQ(done["state"], "completed") << done.dump() << server.Log();
  FetchAndCheck(dir, server, client, id, " --pulse-echo");
  // The Setup: the stainless wall's shear velocity (weld_part.cc), the
  // refracted shear beam.
  auto file = client.Get("/api/v1/jobs/" + id + "/export.nde");
  ASSERT_EQ(file.status, 200);
  const std::string& b = file.body;
  EXPECT_NE(b.find("\"pulseEcho\":{\"probeId\":0}"), std::string::npos);
  EXPECT_NE(b.find("\"transversalVerticalWave\":{\"nominalVelocity\":3100.0}"),
            std::string::npos);
  EXPECT_NE(b.find("\"waveMode\":\"TransversalVertical\""), std::string::npos);
}

TEST(NdeExportOverHttp, UnfinishedDeletedAndPlanJobsAreRefused) {
  TempDir dir;
  ServerProcess server(dir.path() / "nde.db");
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kPlate);
  ASSERT_EQ(part.status, 201) << part.body;
  nlohmann::json job = PlateJob();
  job["part_id"] = part.Json()["id"];
  // Realtime: the scan takes its cell time, so it is still running here.
  job["emulation"]["clock"] = "realtime";
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = submitted.Json()["id"];
  auto running = client.Get("/api/v1/jobs/" + id + "/export.nde");
  EXPECT_EQ(running.status, 409) << running.body;
  EXPECT_EQ(running.Header("content-type"), "application/problem+json");

  ASSERT_EQ(client.Request("POST", "/api/v1/jobs/" + id + "/cancel").status,
            202);
  WaitForJob(client, id, IsTerminal);
  ASSERT_EQ(client.Request("DELETE", "/api/v1/jobs/" + id).status, 204);
  auto deleted = client.Get("/api/v1/jobs/" + id + "/export.nde");
  EXPECT_EQ(deleted.status, 404) << deleted.body;

  const nlohmann::json plan = {
      {"mode", "plan"},
      {"part_id", part.Json()["id"]},
      {"scan",
       {{"surface", "top"},
        {"region_mm", {{"u", {130, 170}}, {"v", {80, 110}}}},
        {"step_pitch_mm", 10},
        {"sampling_pitch_mm", 5}}},
      {"ultrasound", {{"water_path_mm", 60}}},
      {"cell", {{"preset", "dual_staubli"}, {"master_tool", "extension_arm"}}}};
  auto planned = client.Post("/api/v1/jobs", plan);
  ASSERT_EQ(planned.status, 202) << planned.body;
  const std::string plan_id = planned.Json()["id"];
  WaitForJob(client, plan_id, IsTerminal);
  auto not_scan = client.Get("/api/v1/jobs/" + plan_id + "/export.nde");
  EXPECT_EQ(not_scan.status, 422) << not_scan.body;
}

}  // namespace
}  // namespace utcell::testing
