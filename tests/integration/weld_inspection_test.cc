// Pulse-echo weld inspections as jobs over HTTP (mode "pulse_echo_weld",
// issue 31): a circumferential and seed 001's branch weld, three defects each
// placed here, the engine told nothing but the part; each defect found once
// within 1 mm along the weld, in offset and in depth, nothing else.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "server_process.h"

namespace utcell::testing {
namespace {

struct Expected {
  double s, y, d;
};

nlohmann::json Meander(double offset, double length) {
  return {{"type", "meander"},         {"sweep_spacing_mm", 2},
          {"sweep_length_mm", length}, {"sweep_offset_mm", offset},
          {"resolution_mm", 1},        {"speed_mm_per_s", 50}};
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
}

TEST(WeldInspection, CircumferentialWeldThreeDefects) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json job = {{"mode", "pulse_echo_weld"},
                              {"weld",
                               {{"type", "pipe_circumferential_weld"},
                                {"radius_mm", 150},
                                {"z_mm", 0}}},
                              {"motion", Meander(11, 29)},
                              {"inspection",
                               {{"wall_mm", 12},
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
                                   {"height_mm", 1.5}}}}}}};
  // 1 + 12 tan 30° − (12 − 9) tan 30° = 2.73: the far fusion face at 9 mm.
  RunAndCheck(client, job,
              {{60, -3, 8}, {110, -(1 + 3 / std::sqrt(3.0)), 9}, {160, -1, 12}},
              30);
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
                              {"motion", Meander(12, 38)},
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

TEST(WeldInspection, ADefectOutsideTheWallIsRefusedAtItsPointer) {
  TempDir dir;
  ServerProcess server(dir.path() / "w.db");
  HttpClient client(server.port());
  const nlohmann::json job = {{"mode", "pulse_echo_weld"},
                              {"weld",
                               {{"type", "pipe_circumferential_weld"},
                                {"radius_mm", 150},
                                {"z_mm", 0}}},
                              {"motion", Meander(11, 29)},
                              {"inspection",
                               {{"wall_mm", 12},
                                {"defects",
                                 {{{"id", "deep"},
                                   {"type", "side_drilled_hole"},
                                   {"s_mm", 60},
                                   {"d_mm", 11.5}}}}}}};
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
