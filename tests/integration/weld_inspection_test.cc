// Pulse-echo weld inspections as jobs over HTTP (mode "pulse_echo_weld",
// issue 31): a circumferential, an elbow and seed 001's branch weld, three
// defects each placed here, the engine told nothing but the part; each defect
// found once within 1 mm along the weld, in offset and in depth, nothing
// else.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "scan_requests.h"
#include "server_process.h"

namespace utcell::testing {
namespace {

struct Expected {
  double s, y, d;
};

constexpr double kDeg = 57.29577951308232;

// The stored A-scans of a finished weld job against its records.json and
// indications.json (docs/weld-inspection.md "Stored A-scans"): a sample of
// records by index and by (s, y), their tags and peak; each indication's
// peaking A-scan fetched by (s, y) has its largest sample at the indication's
// echo time; hostile queries.
void CheckStoredAscans(HttpClient& client, const std::string& id,
                       const nlohmann::json& dry, const nlohmann::json& recs,
                       const nlohmann::json& indications) {
  const std::string base = "/api/v1/jobs/" + id + "/ascans";
  const std::size_t n = recs["records"].size();
  const std::size_t samples = dry["estimate"]["samples_per_ascan"];
  EXPECT_EQ(dry["estimate"]["ascan_bytes"].get<std::size_t>(), n * samples * 2);
  EXPECT_GT(dry["estimate"]["disk_bytes"].get<std::size_t>(), n * samples * 2);
  for (std::size_t k = 0; k < 9; ++k) {
    const std::size_t index = k * (n - 1) / 8;
    SCOPED_TRACE("record " + std::to_string(index));
    const nlohmann::json& rec = recs["records"][index];
    auto r = client.Get(base + "/" + std::to_string(index));
    ASSERT_EQ(r.status, 200) << r.body;
    const nlohmann::json a = r.Json();
    EXPECT_EQ(a["index"], index);
    EXPECT_EQ(a["records"], n);
    ASSERT_EQ(a["samples"].size(), samples);
    EXPECT_EQ(a["u_mm"].get<double>(), rec[0].get<double>());
    EXPECT_EQ(a["v_mm"].get<double>(), rec[1].get<double>());
    const nlohmann::json& w = a["weld"];
    EXPECT_EQ(w["s_mm"].get<double>(), rec[0].get<double>());
    EXPECT_EQ(w["y_mm"].get<double>(), rec[1].get<double>());
    EXPECT_NEAR(w["joints"]["q1_deg"].get<double>(),
                rec[2].get<double>() * kDeg, 1e-9);
    EXPECT_NEAR(w["joints"]["q2_deg"].get<double>(),
                rec[3].get<double>() * kDeg, 1e-9);
    EXPECT_NEAR(w["joints"]["d3_mm"].get<double>(), rec[4].get<double>(), 1e-9);
    EXPECT_NEAR(w["joints"]["q4_deg"].get<double>(),
                rec[5].get<double>() * kDeg, 1e-9);
    // The beam enters at the probe's exit point.
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(a["position_mm"][c].get<double>(),
                w["X_W_probe"]["position_mm"][c].get<double>());
    }
    int peak = 0;
    for (const auto& x : a["samples"])
      peak = std::max(peak, std::abs(x.get<int>()));
    EXPECT_EQ(peak, rec[7].get<int>());
    auto near =
        client.Get(base + "?u_mm=" + std::to_string(rec[0].get<double>()) +
                   "&v_mm=" + std::to_string(rec[1].get<double>()));
    ASSERT_EQ(near.status, 200) << near.body;
    EXPECT_EQ(near.Json()["index"], index);
    EXPECT_EQ(near.Json()["samples"], a["samples"]);
  }
  ASSERT_FALSE(indications.empty());
  for (const auto& ind : indications) {
    SCOPED_TRACE(ind.dump());
    auto r = client.Get(
        base + "?u_mm=" + std::to_string(ind["probe_s_mm"].get<double>()) +
        "&v_mm=" + std::to_string(ind["probe_y_mm"].get<double>()));
    ASSERT_EQ(r.status, 200) << r.body;
    const nlohmann::json a = r.Json();
    // The peaking pose lies between records (it is the middle of the echo
    // dynamic): the nearest is within half a pitch (1 mm) each way.
    const double distance = a["distance_mm"];
    EXPECT_LE(distance, 0.75);
    std::size_t at = 0;
    int best = -1;
    for (std::size_t j = 0; j < a["samples"].size(); ++j) {
      const int x = std::abs(a["samples"][j].get<int>());
      if (x > best) best = x, at = j;
    }
    const double rate = a["sample_rate_mhz"];
    const double t =
        a["start_us"].get<double>() + static_cast<double>(at) / rate;
    // The largest sample of the RF echo lies within half a period (5 MHz) of
    // its envelope's peak, and the probe `distance` away from the peaking
    // pose changes the sound path by at most that each way (at a shear
    // velocity above 3 mm/µs).
    EXPECT_NEAR(t, ind["time_us"].get<double>(),
                0.1 + 2.0 * distance / 3.0 + 2.0 / rate);
  }
  EXPECT_EQ(client.Get(base + "/" + std::to_string(n)).status, 404);
  EXPECT_EQ(client.Get(base + "/-1").status, 422);
  EXPECT_EQ(client.Get(base + "/x").status, 422);
  EXPECT_EQ(client.Get(base + "?u_mm=-500&v_mm=0").status, 404);
  auto missing = client.Get(base + "?u_mm=10");
  EXPECT_EQ(missing.status, 422);
  EXPECT_NE(missing.body.find("/query/v_mm"), std::string::npos);
  EXPECT_EQ(client.Get("/api/v1/jobs/nosuchjob/ascans/0").status, 404);
}

void RunAndCheck(HttpClient& client, const nlohmann::json& job,
                 const std::vector<Expected>& expected, int per_sweep) {
  auto dry = client.Post("/api/v1/jobs?dry_run=1", job);
  ASSERT_EQ(dry.status, 200) << dry.body;
  const std::size_t records = dry.Json()["estimate"]["points"];
  EXPECT_EQ(records % per_sweep, 0u);
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  const std::string id = submitted.Json()["id"];
  EXPECT_EQ(submitted.Json()["estimate"]["points"].get<std::size_t>(), records);
  auto done = WaitForJob(client, id, IsTerminal, std::chrono::seconds(600));
  ASSERT_EQ(done["state"], "completed") << done.dump();
  const std::string base = "/api/v1/jobs/" + id + "/weld/";

  auto dac = client.Get(base + "dac.json");
  ASSERT_EQ(dac.status, 200) << dac.body;
  EXPECT_EQ(dac.Json()["points"].size(), 5u);

  auto recs = client.Get(base + "records.json").Json();
  EXPECT_EQ(recs["records"].size(), records);
  EXPECT_GE(recs["min_singularity_mm"].get<double>(), 20.0);
  EXPECT_LT(recs["max_grid_error_mm"].get<double>(), 1e-3);
  // Through the emulated RRPR controller at the cell's cycle.
  const nlohmann::json& acq = recs["acquisition"];
  EXPECT_EQ(acq["cycle_s"].get<double>(), 0.004);
  EXPECT_EQ(acq["missed_triggers"].get<int>(), 0);
  EXPECT_LT(acq["max_trigger_error_mm"].get<double>(), 0.05);
  EXPECT_GE(acq["min_singularity_mm"].get<double>(), 20.0);
  std::cout << "acquisition: " << acq.dump() << "\n";

  for (const char* png : {"top.png", "side.png"}) {
    auto r = client.Get(base + png);
    EXPECT_EQ(r.status, 200) << png;
    EXPECT_EQ(r.body.substr(1, 3), "PNG") << png;
  }
  auto views = client.Get(base + "views.json").Json();
  EXPECT_EQ(views["top_db"].size(),
            views["s_count"].get<std::size_t>() *
                views["offset_bins"].get<std::size_t>());

  auto r = client.Get(base + "indications.json");
  ASSERT_EQ(r.status, 200) << r.body;
  const nlohmann::json found = r.Json()["indications"];
  SCOPED_TRACE(found.dump());
  // Nothing where there is no defect.
  ASSERT_EQ(found.size(), expected.size());
  for (const Expected& e : expected) {
    const nlohmann::json* best = nullptr;
    for (const auto& i : found) {
      if (best == nullptr ||
          std::abs(i["s_mm"].get<double>() - e.s) <
              std::abs((*best)["s_mm"].get<double>() - e.s)) {
        best = &i;
      }
    }
    EXPECT_NEAR((*best)["s_mm"].get<double>(), e.s, 1.0);
    EXPECT_NEAR((*best)["y_mm"].get<double>(), e.y, 1.0) << "s = " << e.s;
    EXPECT_NEAR((*best)["d_mm"].get<double>(), e.d, 1.0) << "s = " << e.s;
  }
  EXPECT_EQ(client.Get(base + "nothing.json").status, 404);
  CheckStoredAscans(client, id, dry.Json(), recs, found);
}

// The circumferential weld's inspection: 12 mm steel, an SDH, a far-side
// lack of fusion and a root notch.
nlohmann::json CircumferentialThreeDefects() {
  return {{"wall_mm", 12},
          {"material", "steel"},
          {"defects",
           {{{"id", "sdh"},
             {"type", "side_drilled_hole"},
             {"s_mm", 60},
             {"y_mm", -3},
             {"d_mm", 8},
             {"diameter_mm", 1.0}},
            {{"id", "lof"},
             {"type", "lack_of_fusion"},
             {"s_mm", 110},
             {"d_mm", 9},
             {"side", -1}},
            {{"id", "root"},
             {"type", "notch"},
             {"position", "root"},
             {"s_mm", 160},
             {"y_mm", -1},
             {"height_mm", 1.5}}}}};
}

TEST(WeldInspection, CircumferentialWeldThreeDefects) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json job = CircumferentialWeldInspection(
      WeldMeander(11, 29), CircumferentialThreeDefects());
  // 1 + 12 tan 30° − (12 − 9) tan 30° = 2.73: the far fusion face at 9 mm.
  RunAndCheck(client, job,
              {{60, -3, 8}, {110, -(1 + 3 / std::sqrt(3.0)), 9}, {160, -1, 12}},
              30);
}

// The same weld as a stored part (POST /api/v1/parts: the pipe, its wall,
// material, bead, HAZ and the three defects in weld coordinates), inspected
// by part_id: the job's request is the inline one and its results are the
// inline job's, byte for byte. The part cannot be deleted while the job
// needs it, and the finished job keeps its request once it is.
TEST(WeldInspection, AStoredWeldPartGivesTheInlineJobsResults) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json inline_job = CircumferentialWeldInspection(
      WeldMeander(11, 29), CircumferentialThreeDefects());
  nlohmann::json part = CircumferentialThreeDefects();
  part["name"] = "circumferential weld R 150";
  part["shape"] = inline_job["weld"];
  auto created = client.Post("/api/v1/parts", part);
  ASSERT_EQ(created.status, 201) << created.body;
  const std::string part_id = created.Json()["id"];
  const nlohmann::json stored = client.Get("/api/v1/parts/" + part_id).Json();
  EXPECT_EQ(stored["wall_mm"], 12.0);
  EXPECT_EQ(stored["material"]["shear_m_per_s"], 3230.0);
  EXPECT_EQ(stored["haz_mm"], 3.0);
  EXPECT_EQ(stored["bead"]["cap_width_mm"], 20.0);
  ASSERT_EQ(stored["defects"].size(), 3u);
  EXPECT_EQ(stored["defects"][0]["length_mm"], 10.0);

  nlohmann::json by_part = {{"mode", "pulse_echo_weld"},
                            {"part_id", part_id},
                            {"motion", inline_job["motion"]},
                            {"inspection", nlohmann::json::object()}};
  auto a = client.Post("/api/v1/jobs", inline_job);
  ASSERT_EQ(a.status, 202) << a.body;
  auto b = client.Post("/api/v1/jobs", by_part);
  ASSERT_EQ(b.status, 202) << b.body;
  EXPECT_EQ(a.Json()["estimate"], b.Json()["estimate"]);
  const std::string ida = a.Json()["id"];
  const std::string idb = b.Json()["id"];
  // Queued or running: the part is the job's.
  auto busy = client.Request("DELETE", "/api/v1/parts/" + part_id);
  EXPECT_EQ(busy.status, 409) << busy.body;
  for (const std::string& id : {ida, idb}) {
    auto done = WaitForJob(client, id, IsTerminal, std::chrono::seconds(600));
    ASSERT_EQ(done["state"], "completed") << done.dump();
  }
  const nlohmann::json ja = client.Get("/api/v1/jobs/" + ida).Json();
  const nlohmann::json jb = client.Get("/api/v1/jobs/" + idb).Json();
  EXPECT_EQ(jb["part_id"], part_id);
  EXPECT_FALSE(ja.contains("part_id") && !ja["part_id"].is_null());
  EXPECT_EQ(ja["request"], jb["request"]);
  EXPECT_EQ(jb["request"]["weld"], inline_job["weld"]);
  EXPECT_FALSE(jb["request"].contains("part_id"));
  for (const char* result :
       {"indications.json", "dac.json", "records.json", "top.png"}) {
    auto ra = client.Get("/api/v1/jobs/" + ida + "/weld/" + result);
    auto rb = client.Get("/api/v1/jobs/" + idb + "/weld/" + result);
    ASSERT_EQ(ra.status, 200) << result;
    ASSERT_EQ(rb.status, 200) << result;
    EXPECT_EQ(ra.body, rb.body) << result;
  }
  const nlohmann::json found =
      client.Get("/api/v1/jobs/" + idb + "/weld/indications.json")
          .Json()["indications"];
  EXPECT_EQ(found.size(), 3u) << found.dump();

  // Finished: the part may go; the job keeps its request and results.
  EXPECT_EQ(client.Request("DELETE", "/api/v1/parts/" + part_id).status, 204);
  const nlohmann::json after = client.Get("/api/v1/jobs/" + idb).Json();
  EXPECT_EQ(after["request"], jb["request"]);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + idb + "/weld/indications.json").status,
            200);
  // And a job naming it now: 404, as a scan job's unknown part.
  EXPECT_EQ(client.Post("/api/v1/jobs", by_part).status, 404);
}

TEST(WeldInspection, SeedsBranchWeldThreeDefects) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json job = {{"mode", "pulse_echo_weld"},
                              {"weld",
                               {{"type", "branch_weld"},
                                {"r1_mm", 300},
                                {"r2_mm", 350},
                                {"z0k_mm", -800},
                                {"gamma_deg", 0}}},
                              {"motion", WeldMeander(12, 38)},
                              {"inspection",
                               {{"wall_mm", 15},
                                {"material", "stainless_steel"},
                                {"bead", {{"cap_width_mm", 24}}},
                                {"defects",
                                 {{{"id", "fbh"},
                                   {"type", "flat_bottom_hole"},
                                   {"s_mm", 200},
                                   {"y_mm", 3},
                                   {"d_mm", 10},
                                   {"diameter_mm", 2},
                                   {"tilt_deg", 60}},
                                  {{"id", "sdh"},
                                   {"type", "side_drilled_hole"},
                                   {"s_mm", 400},
                                   {"y_mm", -2},
                                   {"d_mm", 6},
                                   {"diameter_mm", 1.0},
                                   {"length_mm", 8}},
                                  {{"id", "lof"},
                                   {"type", "lack_of_fusion"},
                                   {"s_mm", 600},
                                   {"d_mm", 7},
                                   {"side", 1},
                                   {"length_mm", 12}}}}}}};
  RunAndCheck(client, job,
              {{200, 3, 10}, {400, -2, 6}, {600, 1 + 8 / std::sqrt(3.0), 7}},
              39);
}

// An elbow weld (seed 001's third weld): a long-radius elbow (R_b = 1.5 D)
// on a 100 mm radius pipe bending towards azimuth 90°, the sweeps on the
// elbow's torus, the beam across the weld onto the straight pipe; a hole on
// the torus side at the intrados (s = r·π/2), a near-side lack of fusion
// seen after the skip off the torus' inner surface at the flank (s = r·π),
// a root notch on the straight pipe at the extrados (s = r·3π/2).
TEST(WeldInspection, ElbowWeldThreeDefects) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json job = {{"mode", "pulse_echo_weld"},
                              {"weld",
                               {{"type", "elbow_weld"},
                                {"radius_mm", 100},
                                {"bend_radius_mm", 300},
                                {"z_mm", 0},
                                {"bend_azimuth_deg", 90}}},
                              // Sweeps 3 mm apart: 6,300 A-scans.
                              {"motion", WeldMeander(11, 29, 3)},
                              {"inspection",
                               {{"wall_mm", 12},
                                {"material", "steel"},
                                {"defects",
                                 {{{"id", "sdh"},
                                   {"type", "side_drilled_hole"},
                                   {"s_mm", 157},
                                   {"y_mm", 3},
                                   {"d_mm", 6},
                                   {"diameter_mm", 1.0}},
                                  {{"id", "lof"},
                                   {"type", "lack_of_fusion"},
                                   {"s_mm", 314},
                                   {"d_mm", 7},
                                   {"side", 1}},
                                  {{"id", "root"},
                                   {"type", "notch"},
                                   {"position", "root"},
                                   {"s_mm", 471},
                                   {"y_mm", -1},
                                   {"height_mm", 1.5}}}}}}};
  // 1 + (12 − 7) tan 30°: the near fusion face at 7 mm.
  RunAndCheck(client, job,
              {{157, 3, 6}, {314, 1 + 5 / std::sqrt(3.0), 7}, {471, -1, 12}},
              30);
  // A defect beyond the elbow's 90° bend ((300 − 100)·π/2 = 314 mm on its
  // inner side) is refused at its pointer.
  nlohmann::json far = job;
  far["inspection"]["defects"][0]["y_mm"] = 320;
  auto r = client.Post("/api/v1/jobs", far);
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_NE(r.body.find("/inspection/defects/0/y_mm"), std::string::npos)
      << r.body;
  // So are sweeps that run off it.
  nlohmann::json long_sweeps = job;
  long_sweeps["motion"]["sweep_length_mm"] = 310;
  auto sweeps = client.Post("/api/v1/jobs", long_sweeps);
  ASSERT_EQ(sweeps.status, 422) << sweeps.body;
  EXPECT_NE(sweeps.body.find("/motion/sweep_length_mm"), std::string::npos)
      << sweeps.body;
}

// The stored A-scans count against --max-db-bytes: a weld scan that does not
// fit is refused at submission with 507 and its estimate.
TEST(WeldInspection, AScanBeyondTheQuotaIs507) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db",
                       {"--max-db-bytes", std::to_string(8u << 20)});
  HttpClient client(server.port());
  const nlohmann::json job =
      CircumferentialWeldInspection(WeldMeander(11, 29), {{"wall_mm", 12}});
  auto r = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 507) << r.body;
  EXPECT_GT(r.Json()["estimate"]["disk_bytes"].get<double>(), 8u << 20)
      << r.body;
}

TEST(WeldInspection, ADefectOutsideTheWallIsRefusedAtItsPointer) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json job = CircumferentialWeldInspection(
      WeldMeander(11, 29), {{"wall_mm", 12},
                            {"defects",
                             {{{"id", "deep"},
                               {"type", "side_drilled_hole"},
                               {"s_mm", 60},
                               {"d_mm", 11.5}}}}});
  auto r = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_NE(r.body.find("/inspection/defects/0/d_mm"), std::string::npos)
      << r.body;
  nlohmann::json on_cap = job;
  on_cap["inspection"]["defects"] = nlohmann::json::array();
  on_cap["motion"]["sweep_offset_mm"] = 5;
  auto cap = client.Post("/api/v1/jobs", on_cap);
  ASSERT_EQ(cap.status, 422) << cap.body;
  EXPECT_NE(cap.body.find("/motion/sweep_offset_mm"), std::string::npos)
      << cap.body;
}

}  // namespace
}  // namespace utcell::testing
