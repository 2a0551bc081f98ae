// Through-transmission scan jobs end to end on the real server: seed 000's
// box scan from POST to the last A-scan over HTTP, the stored records checked
// in the SQLite file, and kill -9 at several moments of a running scan.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <random>
#include <set>

#include "database_checks.h"
#include "scan_requests.h"
#include "server_process.h"

namespace utcell::testing {
namespace {

// Seed 000 §5.2: the PMMA box (520 × 500 × 400, 12 mm walls) with discs of 3,
// 4 and 5 mm and a triangle of 10 mm base and 25 mm height taped on the
// scanned wall (depth 0), inside the 200 × 100 mm region.
const char* kPaperBox = R"({
  "name": "PMMA box of seed 000 §5.2", "material": "pmma",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12},
  "defects": [
    {"type": "disc", "surface": "x+", "center_mm": [190, 200], "diameter_mm": 3, "depth_mm": 0, "transmission": 0},
    {"type": "disc", "surface": "x+", "center_mm": [230, 200], "diameter_mm": 4, "depth_mm": 0, "transmission": 0},
    {"type": "disc", "surface": "x+", "center_mm": [270, 200], "diameter_mm": 5, "depth_mm": 0, "transmission": 0},
    {"type": "polygon", "surface": "x+", "vertices_mm": [[305, 187.5], [315, 187.5], [310, 212.5]], "depth_mm": 0, "transmission": 0}
  ]})";

/// Peak |sample| of an A-scan response.
int Peak(const nlohmann::json& ascan) {
  int peak = 0;
  for (const auto& s : ascan["samples"])
    peak = std::max(peak, std::abs(s.get<int>()));
  return peak;
}

TEST(ScanJob, PaperBoxScanFromPostToTheLastAscan) {
#if defined(__SANITIZE_ADDRESS__)
  // Planning the 80 601 points alone takes longer than the job deadline under
  // AddressSanitizer; the release preset runs this test, and the sanitizer
  // build covers the same pipeline with the tube, kill -9 and cancel tests.
  GTEST_SKIP() << "paper-scale scan: run by the release preset";
#endif
  TempDir dir;
  const auto db = dir.path() / "scan.db";
  ServerProcess server(db);
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kPaperBox);
  ASSERT_EQ(part.status, 201) << part.body;
  const std::string part_id = part.Json()["id"];

  // Seed 000 §5.2: a 200 × 100 mm region at 0.5 mm step and sampling pitch.
  auto submitted =
      client.Post("/api/v1/jobs",
                  RasterScanJob(part_id, 150, 350, 150, 250, 0.5, 50, "fast"));
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = submitted.Json()["id"];
  const std::int64_t lines = 201, per_line = 401;
  const std::int64_t total = lines * per_line;
  EXPECT_EQ(submitted.Json()["estimate"]["points"], total);
  EXPECT_EQ(submitted.Json()["estimate"]["ascan_bytes"], total * 1000 * 2);

  // Results of an unfinished job answer 409 (the job is at best planning).
  auto early = client.Get("/api/v1/jobs/" + id + "/ascans/0");
  if (early.status != 200) {
    EXPECT_EQ(early.status, 409) << early.body;
  }

  auto job = WaitForJob(client, id, IsTerminal, std::chrono::seconds(600));
  ASSERT_EQ(job["state"], "completed") << job.dump() << server.Log();
  EXPECT_EQ(job["progress"]["points_done"], total);
  EXPECT_EQ(job["progress"]["points_total"], total);

  // Every record present once, in contiguous chunks.
  const StoredRecords stored = ReadStored(db, id);
  EXPECT_EQ(stored.records, total);
  EXPECT_EQ(stored.scans_row, total);
  EXPECT_TRUE(stored.contiguous);

  // A sample of the records over HTTP: on the planned raster (zigzag along u,
  // lines 0.5 mm apart in v), position in W on the wall's outer face x = 520.
  std::mt19937 rng(3);
  std::uniform_int_distribution<std::int64_t> pick(0, total - 1);
  std::vector<std::int64_t> indices = {0, per_line - 1, per_line, total - 1};
  for (int i = 0; i < 40; ++i) indices.push_back(pick(rng));
  for (std::int64_t index : indices) {
    auto r =
        client.Get("/api/v1/jobs/" + id + "/ascans/" + std::to_string(index));
    ASSERT_EQ(r.status, 200) << r.body.substr(0, 300);
    auto a = r.Json();
    EXPECT_EQ(a["index"], index);
    ASSERT_EQ(a["samples"].size(), 1000u);
    EXPECT_EQ(a["sample_rate_mhz"], 50.0);
    const std::int64_t line = index / per_line;
    const std::int64_t k = index % per_line;
    const double u = 150.0 + 0.5 * (line % 2 == 0 ? k : per_line - 1 - k);
    const double v = 150.0 + 0.5 * line;
    // The record's (u, v) is where the master's program was at the trigger.
    EXPECT_NEAR(a["u_mm"].get<double>(), u, 0.05) << index;
    EXPECT_NEAR(a["v_mm"].get<double>(), v, 0.01) << index;
    EXPECT_EQ(a["line"], line);
    EXPECT_NEAR(a["position_mm"][0].get<double>(), 520.0, 0.05) << index;
    EXPECT_NEAR(a["position_mm"][1].get<double>(), u, 0.05) << index;
    EXPECT_NEAR(a["position_mm"][2].get<double>(), v, 0.05) << index;
  }
  EXPECT_EQ(
      client.Get("/api/v1/jobs/" + id + "/ascans/" + std::to_string(total))
          .status,
      404);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/ascans/-1").status, 422);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/ascans?u_mm=200").status, 422);

  // Over a defect the transmitted pulse is weaker than beside it.
  auto nearest = [&](double u, double v) {
    auto r =
        client.Get("/api/v1/jobs/" + id + "/ascans?u_mm=" + std::to_string(u) +
                   "&v_mm=" + std::to_string(v));
    EXPECT_EQ(r.status, 200) << r.body.substr(0, 300);
    return r.Json();
  };
  const nlohmann::json beside = nearest(250, 235);
  const int sound = Peak(beside);
  EXPECT_GT(sound, 200);
  // Within the scan the nearest record is under half a pitch (0.5 mm) away;
  // far off it there is no A-scan to answer.
  EXPECT_LE(beside["distance_mm"].get<double>(), 0.5 * std::sqrt(2.0) + 0.05);
  auto off = client.Get("/api/v1/jobs/" + id + "/ascans?u_mm=9999&v_mm=200");
  EXPECT_EQ(off.status, 404) << off.body;
  EXPECT_EQ(off.Json()["u_mm"], 9999);
  EXPECT_GT(off.Json()["nearest"]["distance_mm"].get<double>(), 9000.0);
  for (auto [u, v] : {std::pair{190.0, 200.0},
                      {230.0, 200.0},
                      {270.0, 200.0},
                      {310.0, 200.0}}) {
    auto a = nearest(u, v);
    EXPECT_NEAR(a["u_mm"].get<double>(), u, 0.3);
    EXPECT_NEAR(a["v_mm"].get<double>(), v, 0.3);
    EXPECT_LT(Peak(a), 0.95 * sound) << "defect at " << u << ", " << v;
  }
  auto trajectory = client.Get("/api/v1/jobs/" + id + "/trajectory?limit=3");
  EXPECT_EQ(trajectory.status, 200);
  auto acquisition =
      client.Get("/api/v1/jobs/" + id + "/artifacts/acquisition.json");
  ASSERT_EQ(acquisition.status, 200);
  EXPECT_EQ(acquisition.Json()["records"], total);
  EXPECT_EQ(acquisition.Json()["missed_triggers"], 0);

  // The C-scan (seed 000 Fig. 14): every defect found where it is, sized by
  // the beam-aware inversion within 0.5 mm (the -6 dB size beside it).
  auto indications = client.Get("/api/v1/jobs/" + id + "/indications");
  ASSERT_EQ(indications.status, 200) << indications.body;
  const auto items = indications.Json()["items"];
  struct Truth {
    double u, v, diameter;
  };
  // The triangle (10 × 25 mm) as the disc of equal area: sqrt(4 · 125 / π).
  const Truth truths[] = {{190, 200, 3},
                          {230, 200, 4},
                          {270, 200, 5},
                          {310, 200 - 12.5 + 25.0 / 3, 12.616}};
  EXPECT_EQ(items.size(), 4u) << indications.body;
  for (const auto& item : items) {
    std::printf(
        "indication at (%.2f, %.2f) mm: beam-aware %.2f mm, -6 dB %.2f "
        "mm, drop %.2f dB\n",
        item["center_mm"][0].get<double>(), item["center_mm"][1].get<double>(),
        item["equivalent_diameter_mm"].get<double>(),
        item["equivalent_diameter_6db_mm"].get<double>(),
        item["drop_db"].get<double>());
  }
  for (const Truth& t : truths) {
    const nlohmann::json* found = nullptr;
    for (const auto& item : items) {
      if (std::hypot(item["center_mm"][0].get<double>() - t.u,
                     item["center_mm"][1].get<double>() - t.v) < 1.0)
        found = &item;
    }
    ASSERT_NE(found, nullptr) << "no indication within 1 mm of (" << t.u << ", "
                              << t.v << "): " << indications.body;
    EXPECT_NEAR((*found)["equivalent_diameter_mm"].get<double>(), t.diameter,
                0.5)
        << (*found).dump();
    EXPECT_LT((*found)["equivalent_diameter_6db_mm"].get<double>(),
              (*found)["equivalent_diameter_mm"].get<double>());
  }
  auto grid = client.Get("/api/v1/jobs/" + id + "/cscan.json");
  ASSERT_EQ(grid.status, 200);
  const auto g = grid.Json();
  EXPECT_EQ(g["quantity"], "amplitude");
  EXPECT_EQ(g["width"], per_line);
  EXPECT_EQ(g["height"], lines);
  EXPECT_NEAR(g["u0_mm"].get<double>(), 150.0, 0.05);
  EXPECT_NEAR(g["v0_mm"].get<double>(), 150.0, 0.05);
  // Amplitudes are re the sound area, the median cell: 0 dB.
  std::vector<double> cells;
  for (const auto& row : g["values"])
    for (const auto& value : row)
      if (value.is_number()) cells.push_back(value.get<double>());
  ASSERT_FALSE(cells.empty());
  std::sort(cells.begin(), cells.end());
  const std::size_t mid = cells.size() / 2;
  EXPECT_NEAR(
      cells.size() % 2 ? cells[mid] : 0.5 * (cells[mid - 1] + cells[mid]), 0.0,
      1e-9);
  auto png = client.Get("/api/v1/jobs/" + id + "/cscan.png");
  ASSERT_EQ(png.status, 200);
  EXPECT_EQ(png.Header("content-type"), "image/png");
  EXPECT_EQ(png.body.substr(1, 3), "PNG");
  const std::string etag = png.Header("etag");
  ASSERT_FALSE(etag.empty());
  auto again = client.Request("GET", "/api/v1/jobs/" + id + "/cscan.png", "",
                              "application/json", {{"If-None-Match", etag}});
  EXPECT_EQ(again.status, 304);
  auto tof = client.Get("/api/v1/jobs/" + id +
                        "/cscan.png?quantity=tof&palette=viridis");
  EXPECT_EQ(tof.status, 200);
  EXPECT_NE(tof.Header("etag"), etag);
  EXPECT_EQ(
      client.Get("/api/v1/jobs/" + id + "/cscan.png?palette=rainbow").status,
      422);
  for (const char* file : {"cscan.csv", "cscan3d.ply", "cscan3d.glb"}) {
    auto r = client.Get("/api/v1/jobs/" + id + "/" + file);
    EXPECT_EQ(r.status, 200) << file << r.body.substr(0, 200);
  }
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/cscan3d.ply").body.substr(0, 3),
            "ply");
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/cscan3d.glb").body.substr(0, 4),
            "glTF");

  // Deleting the job deletes its A-scans.
  ASSERT_EQ(client.Request("DELETE", "/api/v1/jobs/" + id).status, 204);
  EXPECT_EQ(ReadStored(db, id).records, 0);
  EXPECT_EQ(Integrity(db), "ok");
}

// Seed 000 §5.3 (Fig. 16, 17): the GFRP tube with holes of 3, 3 and 5 mm,
// scanned all round over a 50 mm section (coarser pitch than the paper's
// 0.75 mm to keep the test short): the holes are found at their (u, v), and
// the 3D C-scan is a closed mesh on the outer radius.
TEST(ScanJob, TubeAllRoundFindsTheHolesAndMeshesTheSection) {
#if defined(__SANITIZE_ADDRESS__)
  // Minutes under AddressSanitizer (planning runs again at every restart);
  // the release preset runs it, and the sanitizer build covers the same code
  // with the scan pipeline unit tests, Faults.KillDashNineAtTwoSeededMoments
  // and the cancel test.
  GTEST_SKIP() << "all-round tube scan: run by the release preset";
#endif
  TempDir dir;
  ServerProcess server(dir.path() / "tube.db");
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", R"({
    "name": "GFRP tube of seed 000", "material": "gfrp",
    "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
              "length_mm": 1500, "open_ends": 1},
    "defects": [
      {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1400, 100], "diameter_mm": 3, "depth_mm": 10},
      {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1400, 300], "diameter_mm": 3, "depth_mm": 10},
      {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [1410, 500], "diameter_mm": 5, "depth_mm": 10}]})");
  ASSERT_EQ(part.status, 201) << part.body;
  nlohmann::json job = RasterScanJob(part.Json()["id"], 1380, 1430, 0,
                                     3.14159265358979 * 250, 1.0, 50, "fast");
  job["scan"]["surface"] = "outer";
  job["ultrasound"]["gain_db"] = 32;
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = submitted.Json()["id"];
  const std::int64_t points = submitted.Json()["estimate"]["points"];
  EXPECT_EQ(points, 51 * 785);
  auto done = WaitForJob(client, id, IsTerminal, std::chrono::seconds(600));
  ASSERT_EQ(done["state"], "completed") << done.dump() << server.Log();
  EXPECT_EQ(done["progress"]["points_done"], points);

  auto indications = client.Get("/api/v1/jobs/" + id + "/indications").Json();
  for (const auto& item : indications["items"])
    std::printf(
        "tube indication at (%.2f, %.2f) mm: beam-aware %.2f mm, "
        "-6 dB %.2f mm, drop %.2f dB\n",
        item["center_mm"][0].get<double>(), item["center_mm"][1].get<double>(),
        item["equivalent_diameter_mm"].get<double>(),
        item["equivalent_diameter_6db_mm"].get<double>(),
        item["drop_db"].get<double>());
  EXPECT_EQ(indications["items"].size(), 3u) << indications.dump();
  for (auto [u, v] :
       {std::pair{1400.0, 100.0}, {1400.0, 300.0}, {1410.0, 500.0}}) {
    bool found = false;
    for (const auto& item : indications["items"])
      found |= std::hypot(item["center_mm"][0].get<double>() - u,
                          item["center_mm"][1].get<double>() - v) < 1.5;
    EXPECT_TRUE(found) << "hole at (" << u << ", " << v << ")";
  }

  // The 3D C-scan: binary PLY, every vertex on the outer radius, over the
  // scanned section, closed all round (faces join the last row to the first).
  auto ply = client.Get("/api/v1/jobs/" + id + "/cscan3d.ply");
  ASSERT_EQ(ply.status, 200);
  const std::string& body = ply.body;
  const auto header_end = body.find("end_header\n");
  ASSERT_NE(header_end, std::string::npos);
  const std::string header = body.substr(0, header_end);
  std::size_t vertices = 0, faces = 0;
  std::sscanf(header.substr(header.find("element vertex")).c_str(),
              "element vertex %zu", &vertices);
  std::sscanf(header.substr(header.find("element face")).c_str(),
              "element face %zu", &faces);
  EXPECT_EQ(vertices, 51u * 785u);
  EXPECT_EQ(faces, 2u * 50u * 785u);  // closed in v: 785 strips of quads
  // Vertex: 3 float position, 3 float normal, 3 uchar colour = 27 bytes.
  const char* data = body.data() + header_end + 11;
  double r_min = 1e9, r_max = 0, z_min = 1e9, z_max = 0;
  for (std::size_t i = 0; i < vertices; ++i) {
    float p[3];
    std::memcpy(p, data + i * 27, sizeof p);
    const double r = std::hypot(p[0], p[1]);
    r_min = std::min(r_min, r);
    r_max = std::max(r_max, r);
    z_min = std::min<double>(z_min, p[2]);
    z_max = std::max<double>(z_max, p[2]);
  }
  EXPECT_NEAR(r_min, 125.0, 1e-3);
  EXPECT_NEAR(r_max, 125.0, 1e-3);
  EXPECT_NEAR(z_min, 1380.0, 0.6);
  EXPECT_NEAR(z_max, 1430.0, 0.6);
}

TEST(ScanJob, KillDashNineAtSeveralMomentsThenTheScanCompletesExactly) {
#if defined(__SANITIZE_ADDRESS__)
  // Minutes under AddressSanitizer (planning runs again at every restart);
  // the release preset runs it, and the sanitizer build covers the same code
  // with the scan pipeline unit tests, Faults.KillDashNineAtTwoSeededMoments
  // and the cancel test.
  GTEST_SKIP() << "kill -9 at several moments: run by the release preset";
#endif
  TempDir dir;
  const auto db = dir.path() / "kill.db";
  std::string id;
  std::string part_id;
  // 100 × 20 mm at 0.5 mm: 41 lines of 201 records, about 8 s of cell time
  // at 500 mm/s on the realtime clock (1 kHz triggers).
  const std::int64_t total = 41 * 201;
  {
    ServerProcess server(db);
    HttpClient client(server.port());
    part_id = client.Request("POST", "/api/v1/parts", kPaperBox).Json()["id"];
    auto r = client.Post(
        "/api/v1/jobs",
        RasterScanJob(part_id, 200, 300, 190, 210, 0.5, 500, "realtime"));
    ASSERT_EQ(r.status, 202) << r.body;
    id = r.Json()["id"];
  }
  // Every restart re-plans: about a minute under ASan, more on a loaded
  // machine, hence the 300 s waits (a deadline, not a duration).
  std::set<std::int64_t> seen_at_kill;
  for (const std::int64_t kill_after : {1500, 4000, 6000}) {
    ServerProcess server(db);
    HttpClient client(server.port());
    auto job = WaitForJob(
        client, id,
        [&](const nlohmann::json& j) {
          return IsTerminal(j) ||
                 j["progress"]["points_done"].get<std::int64_t>() >= kill_after;
        },
        std::chrono::seconds(300));
    ASSERT_FALSE(IsTerminal(job)) << job.dump() << server.Log();
    server.Kill();  // SIGKILL mid-scan
    EXPECT_EQ(Integrity(db), "ok");
    const StoredRecords stored = ReadStored(db, id);
    EXPECT_TRUE(stored.contiguous);
    EXPECT_EQ(stored.records, stored.scans_row);
    EXPECT_GE(stored.records, kill_after - 1024);
    seen_at_kill.insert(stored.records);
  }
  EXPECT_EQ(seen_at_kill.size(), 3u);
  ServerProcess server(db);
  HttpClient client(server.port());
  auto job = WaitForJob(client, id, IsTerminal, std::chrono::seconds(300));
  ASSERT_EQ(job["state"], "completed") << job.dump() << server.Log();
  const StoredRecords stored = ReadStored(db, id);
  EXPECT_EQ(stored.records, total);
  EXPECT_EQ(stored.scans_row, total);
  EXPECT_TRUE(stored.contiguous);
  EXPECT_EQ(Integrity(db), "ok");
  // The resumed records are the ones an uninterrupted run gives: on the raster.
  for (std::int64_t index : {0L, 1000L, 2047L, 2048L, 5000L, total - 1}) {
    auto a =
        client.Get("/api/v1/jobs/" + id + "/ascans/" + std::to_string(index))
            .Json();
    const std::int64_t line = index / 201, k = index % 201;
    EXPECT_NEAR(a["u_mm"].get<double>(),
                200.0 + 0.5 * (line % 2 == 0 ? k : 200 - k), 0.05);
    EXPECT_NEAR(a["v_mm"].get<double>(), 190.0 + 0.5 * line, 0.01);
  }
}

TEST(ScanJob, CancelStopsTheScanAndKeepsWhatIsStored) {
  TempDir dir;
  const auto db = dir.path() / "cancel.db";
  ServerProcess server(db);
  HttpClient client(server.port());
  const std::string part_id =
      client.Request("POST", "/api/v1/parts", kPaperBox).Json()["id"];
  const std::string id =
      client
          .Post("/api/v1/jobs", RasterScanJob(part_id, 200, 300, 190, 210, 0.5,
                                              500, "realtime"))
          .Json()["id"];
  // Planning alone takes about a minute under ASan (more on a loaded
  // machine): the default 60 s wait could cancel it before any chunk.
  auto running = WaitForJob(
      client, id,
      [](const nlohmann::json& j) {
        return IsTerminal(j) ||
               j["progress"]["points_done"].get<std::int64_t>() >= 1024;
      },
      std::chrono::seconds(300));
  ASSERT_EQ(running["state"], "scanning") << running.dump();
  ASSERT_EQ(client.Request("POST", "/api/v1/jobs/" + id + "/cancel").status,
            202);
  auto job = WaitForJob(client, id, IsTerminal);
  ASSERT_EQ(job["state"], "cancelled") << job.dump();
  const StoredRecords stored = ReadStored(db, id);
  EXPECT_GE(stored.records, 1024);
  EXPECT_LT(stored.records, 41 * 201);
  EXPECT_TRUE(stored.contiguous);
  EXPECT_EQ(stored.records, stored.scans_row);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/ascans/0").status, 200);
  EXPECT_EQ(client
                .Get("/api/v1/jobs/" + id + "/ascans/" +
                     std::to_string(stored.records))
                .status,
            404);
}

TEST(ScanJob, RequestsTheCellCannotRunAreRefusedBeforeAnyWork) {
  TempDir dir;
  ServerProcess server(dir.path() / "refuse.db");
  HttpClient client(server.port());
  const std::string part_id =
      client.Request("POST", "/api/v1/parts", kPaperBox).Json()["id"];
  // 2000 mm/s at 0.1 mm needs 20 kHz triggers: above the pulser's PRF.
  auto fast = client.Post(
      "/api/v1/jobs",
      RasterScanJob(part_id, 200, 300, 190, 210, 0.1, 2000, "fast"));
  EXPECT_EQ(fast.status, 422) << fast.body;
  EXPECT_NE(fast.body.find("/scan/speed_mm_per_s"), std::string::npos);
  auto job = RasterScanJob(part_id, 200, 300, 190, 210, 0.5, 50, "fast");
  job["emulation"]["missed_trigger_rate"] = 2;
  job["emulation"]["warp"] = 1;
  auto bad = client.Post("/api/v1/jobs", job);
  EXPECT_EQ(bad.status, 422) << bad.body;
  EXPECT_NE(bad.body.find("/emulation/missed_trigger_rate"), std::string::npos);
  EXPECT_NE(bad.body.find("/emulation/warp"), std::string::npos);
  // A pitch that makes billions of points: 422 with the estimate.
  auto huge = client.Post(
      "/api/v1/jobs", RasterScanJob(part_id, 0, 500, 0, 400, 0.1, 10, "fast"));
  EXPECT_EQ(huge.status, 422) << huge.body;
  EXPECT_TRUE(huge.Json().contains("estimate")) << huge.body;
  EXPECT_EQ(client.Get("/api/v1/jobs").Json()["items"].size(), 0u);
}

}  // namespace
}  // namespace utcell::testing
