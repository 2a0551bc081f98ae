#include "api/weld_inspection.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "api/problem.h"
#include "api_test_support.h"

namespace utcell::api {
namespace {

using nlohmann::json;

json Request() {
  return {{"mode", "pulse_echo_weld"},
          {"weld",
           {{"type", "pipe_circumferential_weld"},
            {"radius_mm", 150},
            {"z_mm", 0}}},
          {"motion",
           {{"type", "meander"},
            {"sweep_spacing_mm", 2},
            {"sweep_length_mm", 29},
            {"sweep_offset_mm", 11},
            {"resolution_mm", 1}}},
          {"inspection",
           {{"wall_mm", 12},
            {"defects",
             {{{"id", "a"},
               {"type", "side_drilled_hole"},
               {"s_mm", 60},
               {"y_mm", -3},
               {"d_mm", 8}}}}}}};
}

// The pointers of a refused request's errors.
std::vector<std::string> Pointers(const json& body) {
  try {
    ParseWeldInspection(body, 1000000);
  } catch (const ApiError& e) {
    std::vector<std::string> out;
    for (const FieldError& f : e.errors()) out.push_back(f.pointer);
    if (out.empty()) out.push_back("(" + std::string(e.what()) + ")");
    return out;
  }
  return {};
}

TEST(WeldInspectionTest, DefaultsFilledIn) {
  const WeldInspectionSpec s = ParseWeldInspection(Request(), 1000000);
  EXPECT_EQ(s.part.material.name, "steel");
  EXPECT_EQ(s.part.defects.size(), 1u);
  EXPECT_EQ(
      std::get<welds::SideDrilledHole>(s.part.defects[0].kind).diameter_mm,
      2.4);
  // 60° shear in steel from Rexolite: 38.66° (Snell).
  EXPECT_NEAR(s.probe.wedge.angle_deg, 38.66, 0.01);
  // The block scales with the wall: holes at a quarter to 1.75 walls.
  EXPECT_EQ(s.block.hole_depths_mm.front(), 3.0);
  EXPECT_EQ(s.block.hole_depths_mm.back(), 21.0);
  EXPECT_GT(s.settings.record_length_us, 20.0);
  EXPECT_EQ(s.levels.y_near_mm, 11.0);
  EXPECT_EQ(s.levels.y_far_mm, 40.0);
}

TEST(WeldInspectionTest, BadFieldsNamedByPointer) {
  json deep = Request();
  deep["inspection"]["defects"][0]["d_mm"] = 11.5;
  EXPECT_EQ(Pointers(deep),
            std::vector<std::string>{"/inspection/defects/0/d_mm"});
  json unknown = Request();
  unknown["inspection"]["defects"][0]["colour"] = "red";
  EXPECT_EQ(Pointers(unknown),
            std::vector<std::string>{"/inspection/defects/0/colour"});
  json steep = Request();
  steep["inspection"]["probe"] = {{"refracted_angle_deg", 89.5}};
  EXPECT_EQ(Pointers(steep),
            std::vector<std::string>{"/inspection/probe/refracted_angle_deg"});
  json simple = Request();
  simple["motion"] = {{"type", "simple"}, {"resolution_mm", 1}};
  EXPECT_EQ(Pointers(simple), std::vector<std::string>{"/motion/type"});
  json wall = Request();
  wall["inspection"]["wall_mm"] = 0.5;
  EXPECT_EQ(Pointers(wall), std::vector<std::string>{"/inspection/wall_mm"});
  json radius = Request();
  radius["weld"]["radius_mm"] = -1;
  EXPECT_FALSE(Pointers(radius).empty());
  EXPECT_EQ(Pointers(radius)[0].rfind("/weld", 0), 0u);
}

TEST(WeldInspectionTest, SolidOfScalesTheAttenuationToTheFrequency) {
  const welds::WallMaterial& m = *welds::FindWallMaterial("stainless_steel");
  // 0.04 dB/mm at 5 MHz, f²: 0.16 dB/mm at 10 MHz = 0.01842 Np/mm.
  const ultrasound::Solid s = SolidOf(m, 10.0);
  EXPECT_NEAR(s.shear_np_per_mm, 0.16 * 0.1151292546, 1e-9);
  EXPECT_EQ(s.shear_m_per_s, 3100.0);
}

// The request's weld and part members as a stored part (POST /api/v1/parts).
json PartOf(const json& request) {
  json part = request["inspection"];
  part.erase("probe");
  part["name"] = "circumferential weld";
  part["shape"] = request["weld"];
  part["material"] = part.value("material", json("steel"));
  return part;
}

// The job's request without the members a stored part brings.
json ByPartId(json request, const std::string& id) {
  request.erase("weld");
  for (const char* m : {"wall_mm", "material", "bead", "defects"}) {
    request["inspection"].erase(m);
  }
  request["part_id"] = id;
  return request;
}

struct JobApi {
  testing::TestApi api{{{"pulse_echo_weld", WeldInspectionJobMode()}}};

  std::string StorePart(const json& part) {
    auto r = api.Call("POST", "/api/v1/parts", part.dump());
    EXPECT_EQ(r.status, 201) << r.body;
    return testing::Body(r).value("id", "");
  }
  Response Dry(const json& job) {
    return api.Call("POST", "/api/v1/jobs?dry_run=1", job.dump());
  }
};

TEST(WeldInspectionTest, AStoredWeldPartGivesTheInlineRequest) {
  JobApi j;
  json inline_job = Request();
  inline_job["inspection"]["bead"] = {{"cap_width_mm", 22}};
  const std::string id = j.StorePart(PartOf(inline_job));
  auto a = j.Dry(inline_job);
  ASSERT_EQ(a.status, 200) << a.body;
  auto b = j.Dry(ByPartId(inline_job, id));
  ASSERT_EQ(b.status, 200) << b.body;
  // The same canonical request (the part's members written out in full) and
  // the same estimate.
  EXPECT_EQ(testing::Body(b)["request"], testing::Body(a)["request"]);
  EXPECT_EQ(testing::Body(b)["estimate"], testing::Body(a)["estimate"]);
  const json request = testing::Body(b)["request"];
  EXPECT_FALSE(request.contains("part_id"));
  EXPECT_EQ(request["inspection"]["bead"]["cap_width_mm"], 22.0);
  EXPECT_EQ(request["inspection"]["bead"]["haz_width_mm"], 3.0);
  EXPECT_EQ(request["inspection"]["material"]["shear_m_per_s"], 3230.0);
  EXPECT_EQ(request["inspection"]["defects"][0]["length_mm"], 10.0);
  // The canonical request is itself a valid inline request, of the same spec.
  auto again = j.Dry(request);
  ASSERT_EQ(again.status, 200) << again.body;
  EXPECT_EQ(testing::Body(again)["request"], request);

  // Queued: the job names its part, which cannot be deleted meanwhile.
  auto queued =
      j.api.Call("POST", "/api/v1/jobs", ByPartId(inline_job, id).dump());
  ASSERT_EQ(queued.status, 202) << queued.body;
  auto job = j.api.Call(
      "GET", "/api/v1/jobs/" + testing::Body(queued)["id"].get<std::string>());
  EXPECT_EQ(testing::Body(job)["part_id"], id);
  EXPECT_EQ(testing::Body(job)["request"], request);
  EXPECT_EQ(j.api.Call("DELETE", "/api/v1/parts/" + id).status, 409);
}

TEST(WeldInspectionTest, PartIdRefusals) {
  JobApi j;
  const json inline_job = Request();
  const std::string id = j.StorePart(PartOf(inline_job));
  auto pointers = [&](const Response& r) {
    std::vector<std::string> out;
    for (const auto& e : testing::Body(r).value("errors", json::array())) {
      out.push_back(e["pointer"]);
    }
    return out;
  };
  // Both forms: each inline member named.
  json both = inline_job;
  both["part_id"] = id;
  auto r = j.Dry(both);
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(pointers(r),
            (std::vector<std::string>{"/weld", "/inspection/wall_mm",
                                      "/inspection/defects"}));
  EXPECT_NE(r.body.find("not both"), std::string::npos);
  // Unknown: 404, as a scan job's part_id.
  EXPECT_EQ(j.Dry(ByPartId(inline_job, "nosuchpart")).status, 404);
  EXPECT_EQ(pointers(j.Dry(ByPartId(inline_job, ""))),
            std::vector<std::string>{"/part_id"});
  json number = ByPartId(inline_job, "x");
  number["part_id"] = 7;
  EXPECT_EQ(pointers(j.Dry(number)), std::vector<std::string>{"/part_id"});
  // A plate is no weld part.
  const std::string plate = j.StorePart(json::parse(R"({"name": "p",
      "shape": {"type": "plate", "length_mm": 100, "width_mm": 100,
                "thickness_mm": 10}, "material": "steel"})"));
  auto p = j.Dry(ByPartId(inline_job, plate));
  ASSERT_EQ(p.status, 422) << p.body;
  EXPECT_EQ(pointers(p), std::vector<std::string>{"/part_id"});
  // A weld geometry without its wall (as stored before weld parts had one):
  // the job names what is missing.
  const std::string geometry = j.StorePart(
      {{"name", "g"}, {"shape", inline_job["weld"]}, {"material", "steel"}});
  auto g = j.Dry(ByPartId(inline_job, geometry));
  ASSERT_EQ(g.status, 422) << g.body;
  EXPECT_EQ(pointers(g), std::vector<std::string>{"/part_id"});
  EXPECT_NE(g.body.find("wall_mm"), std::string::npos);
  // The motion is checked against the part's bead: the sweeps must start
  // beyond its cap.
  json wide = PartOf(inline_job);
  wide["bead"] = {{"cap_width_mm", 30}};
  const std::string wide_id = j.StorePart(wide);
  auto c = j.Dry(ByPartId(inline_job, wide_id));
  ASSERT_EQ(c.status, 422) << c.body;
  EXPECT_EQ(pointers(c), std::vector<std::string>{"/motion/sweep_offset_mm"});
}

}  // namespace
}  // namespace utcell::api
