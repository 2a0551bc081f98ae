#include "api/parts_routes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "api/part_json.h"
#include "api_test_support.h"
#include "engine/parts/mesh.h"
#include "storage/job_repository.h"

namespace utcell::api {
namespace {

using nlohmann::json;
using testing::Body;

// The routes under test, whether or not BuildRouter registers them already.
struct PartsApi : testing::TestApi {
  PartsApi() {
    for (const auto& route : router->routes()) {
      if (route.pattern == "/api/v1/parts") return;
    }
    RegisterPartRoutes(*router, context);
  }
};

const char* kPaperBox = R"({
  "name": "PMMA box",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12},
  "material": "pmma",
  "defects": [
    {"type": "disc", "surface": "x+", "center_mm": [190, 200], "diameter_mm": 3},
    {"type": "disc", "surface": "x+", "center_mm": [230, 200], "diameter_mm": 4},
    {"type": "disc", "surface": "x+", "center_mm": [270, 200], "diameter_mm": 5},
    {"type": "polygon", "surface": "x+",
     "vertices_mm": [[305, 187.5], [315, 187.5], [310, 212.5]]}
  ]})";

const char* kPaperTube = R"({
  "name": "GFRP tube",
  "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
            "length_mm": 1500, "open_ends": 1},
  "material": "gfrp",
  "defects": [
    {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [600, 100],
     "diameter_mm": 3, "depth_mm": 10},
    {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [750, 300],
     "diameter_mm": 3, "depth_mm": 10},
    {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [900, 500],
     "diameter_mm": 5, "depth_mm": 10}
  ]})";

const char* kPlate = R"({
  "name": "plate",
  "shape": {"type": "plate", "length_mm": 300, "width_mm": 200, "thickness_mm": 8},
  "material": "aluminium",
  "defects": [{"type": "disc", "surface": "top", "center_mm": [150, 100],
               "diameter_mm": 6, "depth_mm": 4, "transmission": 0.1}]})";

parts::TriangleMesh Panel() {
  parts::TriangleMesh mesh;
  mesh.solid_name = "panel";
  const int nx = 8, ny = 4;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      // A shallow bump so that the panel is not flat.
      const double x = 160.0 * i / nx, y = 80.0 * j / ny;
      mesh.vertices.emplace_back(x, y,
                                 5 * std::sin(std::numbers::pi * x / 160));
    }
  }
  auto at = [&](int i, int j) { return j * (nx + 1) + i; };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      mesh.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      mesh.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  }
  return mesh;
}

std::string Pointers(const Response& r) {
  std::string out;
  const json body = Body(r);  // outlives the loop (a temporary would not)
  for (const auto& e : body["errors"]) {
    out += e["pointer"].get<std::string>() + " ";
  }
  return out;
}

TEST(PartRoutes, PaperBoxIsCreatedFetchedAndHasItsWalls) {
  PartsApi api;
  auto r = api.Call("POST", "/api/v1/parts", kPaperBox);
  ASSERT_EQ(r.status, 201) << r.body;
  json body = Body(r);
  const std::string id = body["id"];
  EXPECT_EQ(r.Header("Location"), "/api/v1/parts/" + id);
  EXPECT_EQ(body["name"], "PMMA box");
  EXPECT_EQ(body["shape"]["type"], "semi_enclosed_box");
  EXPECT_EQ(body["material"]["velocity_m_per_s"], 2700.0);
  EXPECT_EQ(body["defects"].size(), 4u);
  EXPECT_FALSE(body["created_at"].get<std::string>().empty());
  ASSERT_EQ(body["surfaces"].size(), 5u);
  const json& xp = body["surfaces"][1];
  EXPECT_EQ(xp["name"], "x+");
  EXPECT_EQ(xp["u_mm"], json({0.0, 500.0}));
  EXPECT_EQ(xp["v_mm"], json({0.0, 400.0}));
  EXPECT_EQ(xp["wall_thickness_mm"], 12.0);

  auto got = api.Call("GET", std::string(r.Header("Location")));
  ASSERT_EQ(got.status, 200);
  EXPECT_EQ(Body(got), body);
  // What jobs see: the same part through LoadPart.
  auto part = LoadPart(api.db, id);
  EXPECT_EQ(part->defects().size(), 4u);
  EXPECT_EQ(part->GetSurface("x+").wall_thickness_mm(), 12);
}

TEST(PartRoutes, PaperTubeHasThePeriodicOuterSurface) {
  PartsApi api;
  auto r = api.Call("POST", "/api/v1/parts", kPaperTube);
  ASSERT_EQ(r.status, 201) << r.body;
  json outer = Body(r)["surfaces"][0];
  EXPECT_EQ(outer["name"], "outer");
  EXPECT_EQ(outer["u_mm"], json({0.0, 1500.0}));
  EXPECT_NEAR(outer["v_mm"][1].get<double>(), std::numbers::pi * 250, 1e-9);
  EXPECT_EQ(outer["v_periodic"], true);
  EXPECT_EQ(outer["wall_thickness_mm"], 25.0);
}

TEST(PartRoutes, ListIsNewestFirstWithLimitAndCursor) {
  PartsApi api;
  std::vector<std::string> ids;
  for (const char* body : {kPaperBox, kPaperTube, kPlate}) {
    auto r = api.Call("POST", "/api/v1/parts", body);
    ASSERT_EQ(r.status, 201) << r.body;
    ids.push_back(Body(r)["id"]);
  }
  auto all = Body(api.Call("GET", "/api/v1/parts"));
  ASSERT_EQ(all["items"].size(), 3u);
  EXPECT_EQ(all["items"][0]["id"], ids[2]);
  EXPECT_EQ(all["items"][2]["id"], ids[0]);
  EXPECT_TRUE(all["next_cursor"].is_null());
  EXPECT_EQ(all["items"][0]["surfaces"][0]["name"], "top");

  std::vector<std::string> seen;
  std::string target = "/api/v1/parts?limit=2";
  for (int page = 0; page < 5; ++page) {
    auto r = api.Call("GET", target);
    ASSERT_EQ(r.status, 200) << r.body;
    json b = Body(r);
    for (const auto& item : b["items"]) seen.push_back(item["id"]);
    if (b["next_cursor"].is_null()) break;
    target =
        "/api/v1/parts?limit=2&cursor=" + b["next_cursor"].get<std::string>();
  }
  EXPECT_EQ(seen, (std::vector<std::string>{ids[2], ids[1], ids[0]}));

  for (const char* bad : {"/api/v1/parts?limit=0", "/api/v1/parts?limit=1001",
                          "/api/v1/parts?limit=2.5", "/api/v1/parts?limit=x"}) {
    auto r = api.Call("GET", bad);
    EXPECT_EQ(r.status, 422) << bad;
    EXPECT_EQ(Pointers(r), "/query/limit ") << bad;
  }
  auto cursor = api.Call("GET", "/api/v1/parts?cursor=';DROP TABLE parts;--");
  EXPECT_EQ(cursor.status, 422);
  EXPECT_EQ(Pointers(cursor), "/query/cursor ");
  EXPECT_EQ(api.Call("GET", "/api/v1/parts?sort=name").status, 422);
}

TEST(PartRoutes, StlUploadsBinaryAndAscii) {
  PartsApi api;
  const parts::TriangleMesh panel = Panel();
  for (const auto& [stl, type] :
       std::vector<std::pair<std::string, std::string>>{
           {parts::EncodeStlBinary(panel), "model/stl"},
           {parts::EncodeStlAscii(panel), "model/stl"},
           {parts::EncodeStlBinary(panel), "application/sla"}}) {
    auto r = api.Call("POST",
                      "/api/v1/parts?name=curved%20panel&thickness_mm=6&"
                      "material=gfrp",
                      stl, type);
    ASSERT_EQ(r.status, 201) << r.body;
    json body = Body(r);
    EXPECT_EQ(body["name"], "curved panel");
    EXPECT_EQ(body["shape"]["type"], "mesh");
    EXPECT_EQ(body["shape"]["facets"], 64);
    EXPECT_EQ(body["shape"]["solid_name"], "panel");
    EXPECT_EQ(body["mesh_bytes"], stl.size());
    EXPECT_EQ(body["material"]["name"], "gfrp");
    ASSERT_EQ(body["surfaces"].size(), 1u);
    const json& s = body["surfaces"][0];
    EXPECT_EQ(s["name"], "mesh");
    EXPECT_EQ(s["wall_thickness_mm"], 6.0);
    // The bump is symmetric, so the principal axes are x, y, z: u spans the
    // 160 mm side projected onto the x axis, v the 80 mm one.
    const double du = s["u_mm"][1].get<double>() - s["u_mm"][0].get<double>();
    const double dv = s["v_mm"][1].get<double>() - s["v_mm"][0].get<double>();
    EXPECT_NEAR(du, 160, 1e-4);
    EXPECT_NEAR(dv, 80, 1e-4);
    // Loaded again from the stored bytes, it has the same surface.
    auto part = LoadPart(api.db, body["id"]);
    EXPECT_EQ(SurfacesJson(*part), body["surfaces"]);
  }
}

// An upload's defects parameter: a percent-encoded JSON array, stored with
// the part; on a JSON part it is refused like any query parameter.
TEST(PartRoutes, StlUploadTakesItsDefectsFromTheQuery) {
  PartsApi api;
  const std::string stl = parts::EncodeStlBinary(Panel());
  // [{"type":"disc","surface":"mesh","center_mm":[0,0],"diameter_mm":6,
  //   "depth_mm":1,"transmission":0}]
  const std::string defects =
      "%5B%7B%22type%22%3A%22disc%22%2C%22surface%22%3A%22mesh%22%2C"
      "%22center_mm%22%3A%5B0%2C0%5D%2C%22diameter_mm%22%3A6%2C"
      "%22depth_mm%22%3A1%2C%22transmission%22%3A0%7D%5D";
  auto r = api.Call(
      "POST",
      "/api/v1/parts?name=p&thickness_mm=6&material=gfrp&defects=" + defects,
      stl, "model/stl");
  ASSERT_EQ(r.status, 201) << r.body;
  json body = Body(r);
  ASSERT_EQ(body["defects"].size(), 1u);
  EXPECT_EQ(body["defects"][0]["center_mm"], json({0.0, 0.0}));
  auto part = LoadPart(api.db, body["id"]);
  ASSERT_EQ(part->defects().size(), 1u);
  EXPECT_EQ(part->defects()[0].surface, "mesh");
  // Not JSON.
  r = api.Call("POST",
               "/api/v1/parts?name=p&thickness_mm=6&material=gfrp&defects=%5B",
               stl, "model/stl");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Pointers(r), "/query/defects ");
  // A JSON part takes its defects in the body.
  r = api.Call("POST", "/api/v1/parts?defects=%5B%5D",
               R"({"name": "p", "material": "pmma", "shape": {"type": "plate",
                   "length_mm": 10, "width_mm": 10, "thickness_mm": 2}})");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Pointers(r), "/query/defects ");
}

TEST(PartRoutes, BadUploadsAre422Or413) {
  PartsApi api;
  const std::string stl = parts::EncodeStlBinary(Panel());
  std::string lying = stl;
  lying[80] = static_cast<char>(lying[80] + 1);  // count disagrees with size
  auto r = api.Call("POST", "/api/v1/parts?name=p&thickness_mm=6&material=pmma",
                    lying, "model/stl");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Pointers(r), "/body ");

  r = api.Call("POST", "/api/v1/parts?name=p&material=pmma", stl, "model/stl");
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Pointers(r), "/query/thickness_mm ");
  r = api.Call("POST", "/api/v1/parts?name=p&thickness_mm=-3&material=pmma",
               stl, "model/stl");
  EXPECT_EQ(Pointers(r), "/query/thickness_mm ");
  r = api.Call("POST", "/api/v1/parts?thickness_mm=3&material=lead", stl,
               "model/stl");
  EXPECT_EQ(Pointers(r), "/query/name /query/material ");
  r = api.Call("POST",
               "/api/v1/parts?name=p&thickness_mm=3&material=pmma&scale=10",
               stl, "model/stl");
  EXPECT_EQ(Pointers(r), "/query/scale ");
  r = api.Call("POST", "/api/v1/parts?name=p&thickness_mm=3&material=pmma",
               "solid x\nfacet normal 0 0 1\n  outer loop\n", "model/stl");
  EXPECT_EQ(Pointers(r), "/body ");

  api.context.limits.max_body_bytes = 1000;
  r = api.Call("POST", "/api/v1/parts?name=p&thickness_mm=3&material=pmma", stl,
               "model/stl");
  EXPECT_EQ(r.status, 413);
  EXPECT_EQ(Body(api.Call("GET", "/api/v1/parts"))["items"].size(), 0u);
}

TEST(PartRoutes, WeldGeometryIsStoredWithoutSurfaces) {
  PartsApi api;
  auto r = api.Call("POST", "/api/v1/parts", R"({
    "name": "tee", "material": "steel",
    "shape": {"type": "branch_weld", "r1_mm": 40, "r2_mm": 60, "z0k_mm": 300,
              "gamma_deg": 15}})");
  ASSERT_EQ(r.status, 201) << r.body;
  EXPECT_TRUE(Body(r)["surfaces"].empty());
  EXPECT_EQ(Body(r)["shape"]["gamma_deg"], 15.0);
  const auto w = std::get<welds::BranchWeld>(LoadWeld(api.db, Body(r)["id"]));
  EXPECT_DOUBLE_EQ(w.gamma_rad, 15 * std::numbers::pi / 180);
}

// A weld part with its wall: 201 with every member written out, served by
// GET and the list; a defect outside the wall is 422 at its pointer.
TEST(PartRoutes, WeldPartIsStoredWithItsWallAndDefects) {
  PartsApi api;
  const std::string body = R"({
    "name": "tee", "material": "stainless_steel", "wall_mm": 15,
    "shape": {"type": "branch_weld", "r1_mm": 300, "r2_mm": 350,
              "z0k_mm": -800, "gamma_deg": 0},
    "bead": {"cap_width_mm": 24}, "haz_mm": 2.5,
    "defects": [{"id": "sdh", "type": "side_drilled_hole", "s_mm": 400,
                 "y_mm": -2, "d_mm": 6, "diameter_mm": 1, "length_mm": 8}]})";
  auto r = api.Call("POST", "/api/v1/parts", body);
  ASSERT_EQ(r.status, 201) << r.body;
  const std::string id = Body(r)["id"];
  auto got = api.Call("GET", "/api/v1/parts/" + id);
  ASSERT_EQ(got.status, 200);
  EXPECT_EQ(Body(got), Body(r));
  EXPECT_EQ(Body(got)["wall_mm"], 15.0);
  EXPECT_EQ(Body(got)["haz_mm"], 2.5);
  EXPECT_EQ(Body(got)["material"]["shear_m_per_s"], 3100.0);
  EXPECT_EQ(Body(got)["defects"][0]["length_mm"], 8.0);
  auto list = api.Call("GET", "/api/v1/parts");
  ASSERT_EQ(list.status, 200);
  EXPECT_EQ(Body(list)["items"][0]["wall_mm"], 15.0);

  json deep = json::parse(body);
  deep["defects"][0]["d_mm"] = 14.8;
  auto bad = api.Call("POST", "/api/v1/parts", deep.dump());
  ASSERT_EQ(bad.status, 422) << bad.body;
  EXPECT_EQ(Body(bad)["errors"][0]["pointer"], "/defects/0/d_mm");
}

TEST(PartRoutes, ValidationReportsEveryPointer) {
  PartsApi api;
  auto r = api.Call("POST", "/api/v1/parts", R"({
    "name": "",
    "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 0,
              "height_mm": 1e308, "thickness_mm": 12, "colour": "red"},
    "material": "kryptonite",
    "defects": [{"type": "disc", "surface": "inside", "center_mm": [1, 2],
                 "diameter_mm": 3}]})");
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(r.content_type, "application/problem+json");
  const std::string pointers = Pointers(r);
  for (const char* p : {"/name ", "/shape/width_mm ", "/shape/height_mm ",
                        "/shape/colour ", "/material "}) {
    EXPECT_NE(pointers.find(p), std::string::npos) << p << " in " << pointers;
  }
  // Surfaces are only checked once the shape is valid.
  r = api.Call("POST", "/api/v1/parts", R"({
    "name": "b", "material": "pmma",
    "shape": {"type": "plate", "length_mm": 100, "width_mm": 100, "thickness_mm": 5},
    "defects": [{"type": "disc", "surface": "inside", "center_mm": [1, 2],
                 "diameter_mm": 3}]})");
  EXPECT_EQ(Pointers(r), "/defects/0/surface ");
  EXPECT_NE(
      Body(r)["errors"][0]["message"].get<std::string>().find("top, bottom"),
      std::string::npos);
  r = api.Call("POST", "/api/v1/parts", R"({"name": "s", "material": "pmma",
    "shape": {"type": "cone"}})");
  EXPECT_EQ(Pointers(r), "/shape/type ");
  // Ids are the server's: a client-chosen id is an unknown member.
  r = api.Call("POST", "/api/v1/parts", R"({"id": "mine", "name": "s",
    "material": "pmma", "shape": {"type": "plate", "length_mm": 1,
    "width_mm": 1, "thickness_mm": 1}})");
  EXPECT_EQ(Pointers(r), "/id ");
  EXPECT_EQ(Body(api.Call("GET", "/api/v1/parts"))["items"].size(), 0u);
}

TEST(PartRoutes, HostileRequests) {
  PartsApi api;
  auto r = api.Call("POST", "/api/v1/parts", "name=box", "text/plain");
  EXPECT_EQ(r.status, 415);
  EXPECT_NE(r.Header("Accept-Post").find("model/stl"), std::string_view::npos);
  r = api.Call("POST", "/api/v1/parts", R"({"name": "box",)");
  EXPECT_EQ(r.status, 400);
  r = api.Call("POST", "/api/v1/parts", "");
  EXPECT_EQ(r.status, 415);  // no body, no content type
  Request empty;
  empty.method = "POST";
  empty.target = empty.path = "/api/v1/parts";
  empty.query = {{"name", "p"}, {"thickness_mm", "3"}, {"material", "pmma"}};
  empty.headers.insert_or_assign("Content-Type", "model/stl");
  EXPECT_EQ(api.router->Dispatch(empty).status, 400);
  r = api.Call("POST", "/api/v1/parts?name=x", kPlate);
  EXPECT_EQ(r.status, 422);
  EXPECT_EQ(Pointers(r), "/query/name ");
  r = api.Call("POST", "/api/v1/parts", "[1, 2, 3]");
  EXPECT_EQ(r.status, 422);
  r = api.Call("POST", "/api/v1/parts", R"({"name": "\u0000", "shape": 5})");
  EXPECT_EQ(r.status, 422);
  for (const char* id :
       {"1%27%20OR%20%271%27=%271", "%22%3B%20DROP%20TABLE%20parts", "%FF%FE",
        "..", "0000000000000000"}) {
    EXPECT_EQ(api.Call("GET", std::string("/api/v1/parts/") + id).status, 404)
        << id;
    EXPECT_EQ(api.Call("DELETE", std::string("/api/v1/parts/") + id).status,
              404)
        << id;
  }
  EXPECT_EQ(api.Call("PUT", "/api/v1/parts/abc", kPlate).status, 405);
}

TEST(PartRoutes, DeleteIsRefusedWhileAJobUsesThePart) {
  PartsApi api;
  const std::string id = Body(api.Call("POST", "/api/v1/parts", kPlate))["id"];
  const std::string other =
      Body(api.Call("POST", "/api/v1/parts", kPaperBox))["id"];
  storage::JobRepository jobs(api.db);
  storage::NewJob job;
  job.mode = "plan";
  job.request_json = R"({"part_id":")" + id + R"("})";
  job.part_id = id;
  auto queued = jobs.Insert(job);

  auto r = api.Call("DELETE", "/api/v1/parts/" + id);
  EXPECT_EQ(r.status, 409);
  EXPECT_EQ(api.Call("GET", "/api/v1/parts/" + id).status, 200);
  ASSERT_TRUE(jobs.ClaimNext());  // running now
  EXPECT_EQ(api.Call("DELETE", "/api/v1/parts/" + id).status, 409);
  ASSERT_TRUE(jobs.SetState(queued.id, storage::JobState::kCompleted));

  r = api.Call("DELETE", "/api/v1/parts/" + id);
  EXPECT_EQ(r.status, 204);
  EXPECT_TRUE(r.body.empty());
  EXPECT_EQ(api.Call("GET", "/api/v1/parts/" + id).status, 404);
  EXPECT_EQ(api.Call("DELETE", "/api/v1/parts/" + id).status, 404);
  // The finished job keeps its row and loses the reference.
  EXPECT_FALSE(jobs.Get(queued.id)->part_id.has_value());
  EXPECT_EQ(api.Call("GET", "/api/v1/parts/" + other).status, 200);
  try {
    LoadPart(api.db, id);
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 404);
  }
}

TEST(PartRoutes, EveryRouteIsDocumented) {
  PartsApi api;
  int seen = 0;
  for (const auto& route : api.router->routes()) {
    if (!route.pattern.starts_with("/api/v1/parts")) continue;
    ++seen;
    EXPECT_FALSE(route.doc.summary.empty()) << route.pattern;
    EXPECT_FALSE(route.doc.responses.empty()) << route.pattern;
    if (route.method == "POST") {
      std::vector<std::string> types;
      for (const auto& [type, schema] : route.doc.request)
        types.push_back(type);
      EXPECT_NE(std::find(types.begin(), types.end(), "application/json"),
                types.end());
      EXPECT_NE(std::find(types.begin(), types.end(), "model/stl"),
                types.end());
    }
  }
  EXPECT_EQ(seen, 4);
}

}  // namespace
}  // namespace utcell::api
