// Parts and plan-only jobs over HTTP: the paper's box, a plan on its x+ wall,
// the trajectory as JSON and CSV, and the failures a user would hit.
#include <gtest/gtest.h>

#include "server_process.h"

namespace utcell::testing {
namespace {

const char* kBox = R"({
  "name": "PMMA box of seed 000", "material": "pmma",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12},
  "defects": [
    {"type": "disc", "surface": "x+", "center_mm": [200, 200], "diameter_mm": 3, "depth_mm": 6, "transmission": 0},
    {"type": "polygon", "surface": "x+", "vertices_mm": [[280, 180], [290, 180], [285, 205]], "depth_mm": 6, "transmission": 0}
  ]})";

TEST(PlanJob, PartThenPlanThenTrajectory) {
  TempDir dir;
  ServerProcess server(dir.path() / "p.db");
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kBox);
  ASSERT_EQ(part.status, 201) << part.body;
  std::string part_id = part.Json()["id"];
  EXPECT_EQ(part.Header("location"), "/api/v1/parts/" + part_id);

  nlohmann::json job = {{"mode", "plan"},
                        {"part_id", part_id},
                        {"scan",
                         {{"surface", "x+"},
                          {"region_mm", {{"u", {150, 350}}, {"v", {150, 250}}}},
                          {"pattern", "zigzag"},
                          {"scan_axis", "u"},
                          {"step_pitch_mm", 10},
                          {"sampling_pitch_mm", 0.75},
                          {"speed_mm_per_s", 50}}}};
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  std::string id = submitted.Json()["id"];
  EXPECT_EQ(submitted.Json()["estimate"]["points"], 11 * 267);
  auto done = WaitForJob(client, id, IsTerminal);
  ASSERT_EQ(done["state"], "completed") << done.dump();

  auto trajectory = client.Get("/api/v1/jobs/" + id + "/trajectory");
  ASSERT_EQ(trajectory.status, 200) << trajectory.body.substr(0, 300);
  auto t = trajectory.Json();
  ASSERT_EQ(t["points"].size(), 11u * 267u);
  for (const auto& p : t["points"]) {
    EXPECT_NEAR(p["X_W_point"]["position_mm"][0].get<double>(), 520.0, 1e-6);
  }
  auto csv = client.Get("/api/v1/jobs/" + id + "/trajectory?format=csv");
  EXPECT_EQ(csv.status, 200);
  EXPECT_EQ(std::count(csv.body.begin(), csv.body.end(), '\n'), 11 * 267 + 1);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + id + "/report").status, 200);

  // The part is in use while a job that names it waits; a finished job does not
  // hold it.
  EXPECT_EQ(client.Request("DELETE", "/api/v1/parts/" + part_id).status, 204);
}

// Seed 000 Fig. 2: inside the box the probe on the master's flange collides
// with the part; the extension arm reaches the wall from inside.
TEST(PlanJob, ProbeOnTheFlangeCollidesInsideTheBoxTheExtensionArmDoesNot) {
  TempDir dir;
  ServerProcess server(dir.path() / "p.db");
  HttpClient client(server.port());
  std::string part_id =
      client.Request("POST", "/api/v1/parts", kBox).Json()["id"];
  auto plan = [&](const std::string& tool) {
    nlohmann::json job = {
        {"mode", "plan"},
        {"part_id", part_id},
        {"scan",
         {{"surface", "x-"},
          {"region_mm", {{"u", {150, 350}}, {"v", {150, 250}}}},
          {"step_pitch_mm", 10},
          {"sampling_pitch_mm", 2}}},
        {"cell", {{"preset", "dual_staubli"}, {"master_tool", tool}}}};
    std::string id = client.Post("/api/v1/jobs", job).Json()["id"];
    return std::make_pair(id, WaitForJob(client, id, IsTerminal));
  };
  auto [probe_id, probe] = plan("probe");
  ASSERT_EQ(probe["state"], "failed") << probe.dump();
  EXPECT_EQ(probe["error"]["stage"], "cell");
  auto report = client.Get("/api/v1/jobs/" + probe_id + "/report").Json();
  EXPECT_FALSE(report["feasible"].get<bool>());
  bool collides = false;
  for (const auto& check : report["checks"]) {
    collides = collides || (check["check"] == "collision_part" &&
                            check["robot"] == "master");
  }
  EXPECT_TRUE(collides) << report["checks"].dump();
  auto [arm_id, arm] = plan("extension_arm");
  ASSERT_EQ(arm["state"], "completed") << arm.dump();
  auto ok = client.Get("/api/v1/jobs/" + arm_id + "/report").Json();
  EXPECT_TRUE(ok["feasible"].get<bool>());
  EXPECT_GT(ok["min_clearance_mm"].get<double>(), 25.0);
  auto slave =
      client.Get("/api/v1/jobs/" + arm_id + "/trajectory?robot=slave&limit=1")
          .Json();
  EXPECT_EQ(slave["model"], "TX90XL");
  EXPECT_EQ(slave["points"][0]["joints_deg"].size(), 6u);
  auto png = client.Get("/api/v1/jobs/" + arm_id + "/joints.png");
  EXPECT_EQ(png.status, 200);
  EXPECT_EQ(png.Header("content-type"), "image/png");
}

// Seed 001: a plan job on a branch-weld part plans the RRPR manipulator's
// meander.
TEST(PlanJob, BranchWeldPartIsPlannedForTheRrprManipulator) {
  TempDir dir;
  ServerProcess server(dir.path() / "p.db");
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", R"({
    "name": "branch weld of seed 001", "material": "steel",
    "shape": {"type": "branch_weld", "r1_mm": 300, "r2_mm": 350, "z0k_mm": -800,
              "gamma_deg": 0}})");
  ASSERT_EQ(part.status, 201) << part.body;
  nlohmann::json job = {{"mode", "plan"},
                        {"part_id", part.Json()["id"]},
                        {"motion",
                         {{"type", "meander"},
                          {"sweep_spacing_mm", 30},
                          {"sweep_length_mm", 60},
                          {"sweep_offset_mm", 10},
                          {"resolution_mm", 6},
                          {"speed_mm_per_s", 20}}},
                        {"reparametrization", "taylor"}};
  auto submitted = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(submitted.status, 202) << submitted.body;
  std::string id = submitted.Json()["id"];
  auto done = WaitForJob(client, id, IsTerminal);
  ASSERT_EQ(done["state"], "completed") << done.dump();
  auto plan = client.Get("/api/v1/jobs/" + id + "/trajectory").Json();
  EXPECT_GT(plan["points"].size(), 1000u);
  EXPECT_EQ(plan["joints"].size(), plan["points"].size());
  EXPECT_LT(plan["arc_length_error"]["spacing"]["max_abs_mm"].get<double>(),
            0.01)
      << plan["arc_length_error"].dump();
  auto report = client.Get("/api/v1/jobs/" + id + "/report").Json();
  EXPECT_TRUE(report["feasible"].get<bool>());
  auto bad = client.Post("/api/v1/jobs", {{"mode", "plan"},
                                          {"part_id", part.Json()["id"]},
                                          {"motion", {{"type", "zigzag"}}}});
  EXPECT_EQ(bad.status, 422);
}

TEST(PlanJob, InvalidAndOversizedPlansAreRefusedBeforeAnyWork) {
  TempDir dir;
  ServerProcess server(dir.path() / "p.db");
  HttpClient client(server.port());
  std::string part_id =
      client.Request("POST", "/api/v1/parts", kBox).Json()["id"];
  nlohmann::json huge = {{"mode", "plan"},
                         {"part_id", part_id},
                         {"scan",
                          {{"surface", "x+"},
                           {"step_pitch_mm", 1e-4},
                           {"sampling_pitch_mm", 1e-4}}}};
  auto r = client.Post("/api/v1/jobs", huge);
  EXPECT_EQ(r.status, 422);
  EXPECT_GT(r.Json()["estimate"]["points"].get<double>(), 1e9) << r.body;
  nlohmann::json wrong = {
      {"mode", "plan"},
      {"part_id", part_id},
      {"scan",
       {{"surface", "roof"}, {"step_pitch_mm", 0}, {"sampling_pitch_mm", 1}}}};
  auto w = client.Post("/api/v1/jobs", wrong);
  EXPECT_EQ(w.status, 422);
  EXPECT_EQ(w.Json()["errors"].size(), 2u) << w.body;
  auto none = client.Post("/api/v1/jobs", {{"mode", "plan"},
                                           {"part_id", "ffffffffffffffff"},
                                           {"scan", {{"surface", "x+"}}}});
  EXPECT_EQ(none.status, 404);
  EXPECT_EQ(client.Get("/api/v1/jobs").Json()["items"].size(), 0u);
}

}  // namespace
}  // namespace utcell::testing
