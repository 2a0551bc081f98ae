#include "api/part_json.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <numbers>
#include <random>
#include <set>

#include "api/weld_part_json.h"
#include "engine/core/errors.h"
#include "storage/database.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/part_repository.h"

namespace utcell::api {
namespace {

using nlohmann::json;

// Seed 000 §5.2: the PMMA box 520 × 500 × 400 mm, 12 mm walls, discs of 3, 4
// and 5 mm and a triangle of 10 mm base and 25 mm height taped on the x+ wall,
// inside the scanned region u 150–350, v 150–250.
json PaperBox() {
  return json::parse(R"({
    "name": "PMMA box",
    "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
              "height_mm": 400, "thickness_mm": 12},
    "material": "pmma",
    "defects": [
      {"type": "disc", "surface": "x+", "center_mm": [190, 200], "diameter_mm": 3},
      {"type": "disc", "surface": "x+", "center_mm": [230, 200], "diameter_mm": 4,
       "depth_mm": 0, "transmission": 0.0},
      {"type": "disc", "surface": "x+", "center_mm": [270, 200], "diameter_mm": 5},
      {"type": "polygon", "surface": "x+",
       "vertices_mm": [[305, 187.5], [315, 187.5], [310, 212.5]]}
    ]})");
}

// Seed 000 §5.3: the GFRP tube OD 250 mm, wall 25 mm, 1500 mm long, one end
// closed, with holes of 3, 3 and 5 mm, all 10 mm deep.
json PaperTube() {
  return json::parse(R"({
    "name": "GFRP tube",
    "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
              "length_mm": 1500, "open_ends": 1},
    "material": "gfrp",
    "defects": [
      {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [600, 100],
       "diameter_mm": 3, "depth_mm": 10},
      {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [750, 100],
       "diameter_mm": 3, "depth_mm": 10},
      {"type": "flat_bottom_hole", "surface": "outer", "center_mm": [900, 100],
       "diameter_mm": 5, "depth_mm": 10}
    ]})");
}

json Plate() {
  return json::parse(R"({
    "name": "plate",
    "shape": {"type": "plate", "length_mm": 300, "width_mm": 200, "thickness_mm": 8},
    "material": {"name": "custom", "velocity_m_per_s": 2500,
                 "density_kg_per_m3": 1500, "attenuation_db_per_mm": 0.2,
                 "attenuation_ref_mhz": 5}})");
}

// The errors of a 422 as pointer → message.
std::map<std::string, std::string> Errors(const json& body) {
  try {
    DecodePart(body);
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    std::map<std::string, std::string> out;
    for (const auto& f : e.errors()) out[f.pointer] = f.message;
    return out;
  }
  ADD_FAILURE() << "decoded without error: " << body.dump();
  return {};
}

// A flat rectangular panel meshed as a grid in the z = 0 plane, facing +z.
parts::TriangleMesh Panel(double lx, double ly, int nx, int ny) {
  parts::TriangleMesh mesh;
  mesh.solid_name = "panel";
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) {
      mesh.vertices.emplace_back(lx * i / nx, ly * j / ny, 0.0);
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

const json* Surface(const json& spec, const std::string& name) {
  for (const auto& s : spec["surfaces"]) {
    if (s["name"] == name) return &s;
  }
  return nullptr;
}

TEST(PartJson, PaperBoxHasTheFiveWallsWithTheirBounds) {
  DecodedPart d = DecodePart(PaperBox());
  ASSERT_TRUE(d.part);
  EXPECT_EQ(d.shape_type, "semi_enclosed_box");
  EXPECT_EQ(d.part->SurfaceNames(),
            (std::vector<std::string>{"x-", "x+", "y-", "y+", "bottom"}));
  EXPECT_EQ(d.part->defects().size(), 4u);
  const json* xp = Surface(d.spec, "x+");
  ASSERT_TRUE(xp);
  // On x+ u runs along y (0..W = 500) and v = z (0..H = 400).
  EXPECT_EQ((*xp)["u_mm"], json({0.0, 500.0}));
  EXPECT_EQ((*xp)["v_mm"], json({0.0, 400.0}));
  EXPECT_EQ((*xp)["v_periodic"], false);
  EXPECT_EQ((*xp)["wall_thickness_mm"], 12.0);
  EXPECT_EQ((*Surface(d.spec, "y-"))["u_mm"], json({0.0, 520.0}));
  EXPECT_EQ((*Surface(d.spec, "bottom"))["v_mm"], json({0.0, 500.0}));
  // The material is resolved to the library's numbers.
  EXPECT_EQ(d.spec["material"]["name"], "pmma");
  EXPECT_EQ(d.spec["material"]["velocity_m_per_s"], 2700.0);
  EXPECT_EQ(d.spec["material"]["density_kg_per_m3"], 1180.0);
  // Defaults are filled in; the triangle has 10 mm base and 25 mm height.
  EXPECT_EQ(d.spec["defects"][0]["depth_mm"], 0.0);
  EXPECT_EQ(d.spec["defects"][0]["transmission"], 0.0);
  const auto& tri = d.part->defects()[3];
  EXPECT_EQ(tri.type, parts::DefectType::kPolygon);
  EXPECT_DOUBLE_EQ(std::abs(parts::PolygonArea(tri.vertices_mm)),
                   0.5 * 10 * 25);
  for (const auto& defect : d.part->defects()) {
    Eigen::Vector2d c;
    double r;
    parts::BoundingCircle(defect, c, r);
    EXPECT_GE(c.x() - r, 150);
    EXPECT_LE(c.x() + r, 350);
    EXPECT_GE(c.y() - r, 150);
    EXPECT_LE(c.y() + r, 250);
  }
}

TEST(PartJson, PaperTubeOuterSurfaceIsPeriodicOverPiTimesOd) {
  DecodedPart d = DecodePart(PaperTube());
  ASSERT_TRUE(d.part);
  ASSERT_EQ(d.spec["surfaces"].size(), 1u);
  const json& outer = d.spec["surfaces"][0];
  EXPECT_EQ(outer["name"], "outer");
  EXPECT_EQ(outer["u_mm"], json({0.0, 1500.0}));
  EXPECT_DOUBLE_EQ(outer["v_mm"][0].get<double>(), 0.0);
  EXPECT_NEAR(outer["v_mm"][1].get<double>(), std::numbers::pi * 250, 1e-9);
  EXPECT_NEAR(outer["v_mm"][1].get<double>(), 785.398, 1e-3);
  EXPECT_EQ(outer["v_periodic"], true);
  EXPECT_EQ(outer["wall_thickness_mm"], 25.0);
  EXPECT_EQ(d.spec["shape"]["open_ends"], 1);
  std::vector<double> diameters;
  for (const auto& defect : d.part->defects()) {
    EXPECT_EQ(defect.type, parts::DefectType::kFlatBottomHole);
    EXPECT_EQ(defect.depth_mm, 10.0);
    diameters.push_back(defect.diameter_mm);
  }
  EXPECT_EQ(diameters, (std::vector<double>{3, 3, 5}));
  EXPECT_FALSE(d.spec["defects"][0].contains("transmission"));
  EXPECT_EQ(d.spec["material"]["name"], "gfrp");
}

TEST(PartJson, PlateWithCustomMaterialObject) {
  DecodedPart d = DecodePart(Plate());
  ASSERT_TRUE(d.part);
  EXPECT_EQ(d.part->SurfaceNames(),
            (std::vector<std::string>{"top", "bottom"}));
  EXPECT_EQ(d.part->material().velocity_m_per_s, 2500.0);
  EXPECT_EQ(d.spec["material"]["attenuation_exponent"], 1.0);  // default
  EXPECT_EQ((*Surface(d.spec, "top"))["u_mm"], json({0.0, 300.0}));
  EXPECT_EQ((*Surface(d.spec, "top"))["v_mm"], json({0.0, 200.0}));
  EXPECT_TRUE(d.spec["defects"].empty());
  // Tube open_ends defaults to 2.
  json tube = PaperTube();
  tube["shape"].erase("open_ends");
  EXPECT_EQ(DecodePart(tube).spec["shape"]["open_ends"], 2);
}

TEST(PartJson, EveryProblemIsReportedWithItsPointer) {
  json body = PaperBox();
  body.erase("name");
  body["shape"]["length_mm"] = -5;
  body["shape"]["width_mm"] = 1e308;
  body["shape"]["heigth_mm"] = 400;  // typo
  body["material"] = "unobtainium";
  body["colour"] = "red";
  auto errors = Errors(body);
  EXPECT_EQ(errors.count("/name"), 1u);
  EXPECT_EQ(errors.count("/shape/length_mm"), 1u);
  EXPECT_EQ(errors.count("/shape/width_mm"), 1u);
  EXPECT_EQ(errors.count("/shape/heigth_mm"), 1u);
  EXPECT_EQ(errors.count("/colour"), 1u);
  ASSERT_EQ(errors.count("/material"), 1u);
  EXPECT_NE(errors["/material"].find("pmma"), std::string::npos);
  EXPECT_NE(errors["/material"].find("gfrp"), std::string::npos);
}

TEST(PartJson, DefectProblemsAreAllReported) {
  json body = PaperBox();
  body["defects"][0]["surface"] = "z+";
  body["defects"][1]["center_mm"] = {499, 200};  // 4 mm disc sticks out
  body["defects"][2]["depth_mm"] = 12;           // = wall thickness
  body["defects"][3]["vertices_mm"] = {
      {300, 180}, {330, 220}, {330, 180}, {300, 200}};  // a bow tie
  body["defects"].push_back({{"type", "disc"},
                             {"surface", "x+"},
                             {"center_mm", {100, "a"}},
                             {"diameter_mm", 0}});
  body["defects"].push_back({{"type", "crack"}, {"surface", "x+"}});
  body["defects"].push_back({{"type", "polygon"},
                             {"surface", "x+"},
                             {"vertices_mm", {{10, 10}, {20, 10}, {15, 500}}}});
  body["defects"].push_back({{"type", "flat_bottom_hole"},
                             {"surface", "x+"},
                             {"center_mm", {100, 100}},
                             {"diameter_mm", 3},
                             {"transmission", 0.5}});
  auto errors = Errors(body);
  ASSERT_EQ(errors.count("/defects/0/surface"), 1u);
  EXPECT_NE(errors["/defects/0/surface"].find("x-, x+, y-, y+, bottom"),
            std::string::npos);
  EXPECT_EQ(errors.count("/defects/1/center_mm"), 1u);
  EXPECT_EQ(errors.count("/defects/2/depth_mm"), 1u);
  ASSERT_EQ(errors.count("/defects/3/vertices_mm"), 1u);
  EXPECT_NE(errors["/defects/3/vertices_mm"].find("intersects"),
            std::string::npos);
  EXPECT_EQ(errors.count("/defects/4/center_mm/1"), 1u);
  EXPECT_EQ(errors.count("/defects/4/diameter_mm"), 1u);
  EXPECT_EQ(errors.count("/defects/5/type"), 1u);
  EXPECT_EQ(errors.count("/defects/6/vertices_mm/2"), 1u);  // v = 500 > 400
  EXPECT_EQ(errors.count("/defects/7/transmission"), 1u);   // not for holes
  EXPECT_EQ(errors.count("/defects/7/depth_mm"), 1u);  // required for holes
}

TEST(PartJson, WallsThatDoNotFitAreRefused) {
  json box = PaperBox();
  box["shape"]["thickness_mm"] = 260;  // = half the length
  EXPECT_EQ(Errors(box).count("/shape/thickness_mm"), 1u);
  json tube = PaperTube();
  tube["shape"]["thickness_mm"] = 125;  // = half the OD
  EXPECT_EQ(Errors(tube).count("/shape/thickness_mm"), 1u);
  tube = PaperTube();
  tube["shape"]["open_ends"] = 3;
  EXPECT_EQ(Errors(tube).count("/shape/open_ends"), 1u);
  json plate = Plate();
  plate["shape"]["thickness_mm"] = 0;
  plate["shape"]["length_mm"] = "300";
  auto errors = Errors(plate);
  EXPECT_EQ(errors.count("/shape/thickness_mm"), 1u);
  EXPECT_EQ(errors.count("/shape/length_mm"), 1u);
}

TEST(PartJson, UnknownShapeTypeListsTheKnownOnes) {
  json body = Plate();
  body["shape"] = {{"type", "sphere"}, {"radius_mm", 5}};
  auto errors = Errors(body);
  ASSERT_EQ(errors.count("/shape/type"), 1u);
  for (const auto& t : PartShapeTypes()) {
    EXPECT_NE(errors["/shape/type"].find(t), std::string::npos) << t;
  }
  body["shape"] = {{"type", "mesh"}, {"thickness_mm", 5}};
  errors = Errors(body);
  ASSERT_EQ(errors.count("/shape/type"), 1u);
  EXPECT_NE(errors["/shape/type"].find("model/stl"), std::string::npos);
  body["shape"] = json::array();
  EXPECT_EQ(Errors(body).count("/shape"), 1u);
  EXPECT_EQ(Errors(json::array()).count(""), 1u);
}

TEST(PartJson, MaterialObjectMembersAreChecked) {
  json body = Plate();
  body["material"]["velocity_m_per_s"] = 50;
  body["material"]["density_kg_per_m3"] = -1;
  body["material"].erase("attenuation_ref_mhz");
  body["material"]["attenuation_exponent"] = "one";
  body["material"]["speed"] = 1;
  auto errors = Errors(body);
  EXPECT_EQ(errors.count("/material/velocity_m_per_s"), 1u);
  EXPECT_EQ(errors.count("/material/density_kg_per_m3"), 1u);
  EXPECT_EQ(errors.count("/material/attenuation_ref_mhz"), 1u);
  EXPECT_EQ(errors.count("/material/attenuation_exponent"), 1u);
  EXPECT_EQ(errors.count("/material/speed"), 1u);
  body["material"] = 42;
  EXPECT_EQ(Errors(body).count("/material"), 1u);
  body["material"] = "acrylic";  // an alias of the library
  EXPECT_EQ(DecodePart(body).spec["material"]["name"], "pmma");
}

TEST(PartJson, DefectAndVertexCountsAreLimited) {
  json body = Plate();
  body["defects"] = json::array();
  for (size_t i = 0; i <= kMaxDefects; ++i) {
    body["defects"].push_back({{"type", "disc"},
                               {"surface", "top"},
                               {"center_mm", {100, 100}},
                               {"diameter_mm", 1}});
  }
  EXPECT_EQ(Errors(body).count("/defects"), 1u);
  json polygon = {{"type", "polygon"}, {"surface", "top"}};
  json vertices = json::array();
  for (size_t i = 0; i <= kMaxPolygonVertices; ++i) {
    const double a = 2 * std::numbers::pi * i / (kMaxPolygonVertices + 1);
    vertices.push_back({150 + 50 * std::cos(a), 100 + 50 * std::sin(a)});
  }
  polygon["vertices_mm"] = vertices;
  body["defects"] = {polygon};
  EXPECT_EQ(Errors(body).count("/defects/0/vertices_mm"), 1u);
  vertices.erase(vertices.begin());  // now exactly at the limit: accepted
  body["defects"][0]["vertices_mm"] = vertices;
  EXPECT_EQ(DecodePart(body).part->defects()[0].vertices_mm.size(),
            kMaxPolygonVertices);
  body["defects"][0]["vertices_mm"] = {{1, 1}, {2, 2}};
  EXPECT_EQ(Errors(body).count("/defects/0/vertices_mm"), 1u);
}

// Property: a random disc on the plate decodes exactly when it fits inside the
// top surface (and its depth inside the wall); otherwise the pointer names it.
TEST(PartJson, RandomDiscsAreAcceptedExactlyWhenTheyFit) {
  std::mt19937 rng(20240501);
  std::uniform_real_distribution<double> u(-20, 320), v(-20, 220), dia(0.5, 40),
      depth(0, 10);
  int accepted = 0, refused = 0;
  for (int k = 0; k < 300; ++k) {
    const double cu = u(rng), cv = v(rng), d = dia(rng), z = depth(rng);
    json body = Plate();
    body["defects"] = {{{"type", "disc"},
                        {"surface", "top"},
                        {"center_mm", {cu, cv}},
                        {"diameter_mm", d},
                        {"depth_mm", z}}};
    const bool fits = cu - d / 2 >= 0 && cu + d / 2 <= 300 && cv - d / 2 >= 0 &&
                      cv + d / 2 <= 200;
    const bool shallow = z < 8;
    try {
      DecodedPart part = DecodePart(body);
      EXPECT_TRUE(fits && shallow) << cu << " " << cv << " " << d << " " << z;
      EXPECT_EQ(part.part->defects()[0].center_mm.x(), cu);
      ++accepted;
    } catch (const ApiError& e) {
      ++refused;
      EXPECT_FALSE(fits && shallow);
      std::set<std::string> pointers;
      for (const auto& f : e.errors()) pointers.insert(f.pointer);
      if (!fits) {
        EXPECT_TRUE(pointers.count("/defects/0/center_mm"));
      } else {
        EXPECT_TRUE(pointers.count("/defects/0/depth_mm"));
      }
    }
  }
  EXPECT_GT(accepted, 30);
  EXPECT_GT(refused, 30);
}

TEST(PartJson, WeldGeometriesConvertDegreesAndHaveNoSurfaces) {
  json body = {{"name", "branch"},
               {"shape",
                {{"type", "branch_weld"},
                 {"r1_mm", 50},
                 {"r2_mm", 80},
                 {"z0k_mm", 200},
                 {"gamma_deg", 30}}},
               {"material", "steel"}};
  DecodedPart d = DecodePart(body);
  EXPECT_FALSE(d.part);
  ASSERT_TRUE(d.weld);
  const auto& w = std::get<welds::BranchWeld>(*d.weld);
  EXPECT_DOUBLE_EQ(w.gamma_rad, std::numbers::pi / 6);
  EXPECT_EQ(w.r2_mm, 80);
  EXPECT_TRUE(d.spec["surfaces"].empty());
  EXPECT_EQ(d.spec["shape"]["gamma_deg"], 30.0);

  body["shape"]["r1_mm"] = 90;  // r1 > r2: no such geometry
  EXPECT_EQ(Errors(body).count("/shape/r1_mm"), 1u);
  body["shape"]["r1_mm"] = 50;
  // Defects of a weld part are in weld coordinates, with the wall.
  body["defects"] = {{{"type", "disc"}}};
  auto weld_errors = Errors(body);
  EXPECT_EQ(weld_errors.count("/wall_mm"), 1u);
  EXPECT_EQ(weld_errors.count("/defects/0/type"), 1u);
  EXPECT_EQ(weld_errors.count("/defects/0/id"), 1u);
  body.erase("defects");

  json elbow = {{"name", "elbow"},
                {"shape",
                 {{"type", "elbow_weld"},
                  {"radius_mm", 100},
                  {"bend_radius_mm", 90},
                  {"z_mm", 0},
                  {"bend_azimuth_deg", 400}}},
                {"material", "steel"}};
  auto errors = Errors(elbow);
  EXPECT_EQ(errors.count("/shape/bend_azimuth_deg"), 1u);
  elbow["shape"]["bend_azimuth_deg"] = 90;
  EXPECT_EQ(Errors(elbow).count("/shape/bend_radius_mm"), 1u);
  elbow["shape"]["bend_radius_mm"] = 300;
  const welds::ElbowWeld e =
      std::get<welds::ElbowWeld>(*DecodePart(elbow).weld);
  EXPECT_DOUBLE_EQ(e.bend_azimuth_rad, std::numbers::pi / 2);

  json circ = {{"name", "c"},
               {"shape",
                {{"type", "pipe_circumferential_weld"},
                 {"radius_mm", 100},
                 {"z_mm", 50}}},
               {"material", "steel"}};
  EXPECT_EQ(std::get<welds::CircumferentialWeld>(*DecodePart(circ).weld).z_mm,
            50);
  json lon = {{"name", "l"},
              {"shape",
               {{"type", "pipe_longitudinal_weld"},
                {"radius_mm", 100},
                {"azimuth_deg", 180},
                {"z_start_mm", 0},
                {"length_mm", 0}}},
              {"material", "steel"}};
  EXPECT_EQ(Errors(lon).count("/shape/length_mm"), 1u);
  lon["shape"]["length_mm"] = 400;
  EXPECT_DOUBLE_EQ(
      std::get<welds::LongitudinalWeld>(*DecodePart(lon).weld).azimuth_rad,
      std::numbers::pi);
}

// The circumferential weld of tests/integration/weld_inspection_test.cc as a
// stored part: R 150, 12 mm steel, an SDH, a far-side lack of fusion and a
// root notch.
json CircumferentialWeldPart() {
  return json::parse(R"({
    "name": "circumferential weld",
    "shape": {"type": "pipe_circumferential_weld", "radius_mm": 150,
              "z_mm": 0},
    "material": "steel",
    "wall_mm": 12,
    "bead": {"cap_width_mm": 20, "bevel_angle_deg": 30},
    "haz_mm": 4,
    "defects": [
      {"id": "sdh", "type": "side_drilled_hole", "s_mm": 60, "y_mm": -3,
       "d_mm": 8, "diameter_mm": 1.0},
      {"id": "lof", "type": "lack_of_fusion", "s_mm": 110, "d_mm": 9,
       "side": -1},
      {"id": "root", "type": "notch", "position": "root", "s_mm": 160,
       "y_mm": -1, "height_mm": 1.5}
    ]})");
}

TEST(PartJson, WeldPartCarriesItsWallMaterialBeadHazAndDefects) {
  const DecodedPart d = DecodePart(CircumferentialWeldPart());
  ASSERT_TRUE(d.weld);
  ASSERT_TRUE(d.weld_part);
  EXPECT_FALSE(d.part);
  const welds::WeldPart& w = *d.weld_part;
  EXPECT_EQ(w.wall_mm, 12.0);
  EXPECT_EQ(w.material.shear_m_per_s, 3230.0);
  EXPECT_EQ(w.bead.haz_width_mm, 4.0);
  EXPECT_EQ(w.bead.root_width_mm, 2.0);  // the default
  ASSERT_EQ(w.defects.size(), 3u);
  EXPECT_EQ(std::get<welds::SideDrilledHole>(w.defects[0].kind).length_mm,
            10.0);
  EXPECT_EQ(std::get<welds::LackOfFusion>(w.defects[1].kind).side, -1);
  EXPECT_TRUE(std::get<welds::Notch>(w.defects[2].kind).root);
  // The stored spec: every member written out, the material resolved.
  EXPECT_EQ(d.spec["wall_mm"], 12.0);
  EXPECT_EQ(d.spec["haz_mm"], 4.0);
  EXPECT_EQ(d.spec["material"]["longitudinal_m_per_s"], 5920.0);
  EXPECT_EQ(d.spec["material"]["shear_db_per_mm"], 0.01);
  EXPECT_EQ(d.spec["bead"], json({{"cap_width_mm", 20.0},
                                  {"root_width_mm", 2.0},
                                  {"bevel_angle_deg", 30.0},
                                  {"reinforcement_mm", 2.0}}));
  EXPECT_EQ(d.spec["defects"][0], json({{"id", "sdh"},
                                        {"type", "side_drilled_hole"},
                                        {"s_mm", 60.0},
                                        {"y_mm", -3.0},
                                        {"d_mm", 8.0},
                                        {"diameter_mm", 1.0},
                                        {"length_mm", 10.0}}));
  EXPECT_FALSE(d.spec["defects"][1].contains("y_mm"));  // on its fusion face
  EXPECT_FALSE(d.spec["defects"][2].contains("d_mm"));  // at the root
  EXPECT_EQ(d.spec["defects"][2]["position"], "root");
  EXPECT_TRUE(d.spec["surfaces"].empty());

  // Stored and read back: the same spec, the same part.
  storage::Database db = storage::OpenAndMigrate(":memory:");
  storage::PartRepository repo(db);
  const auto record = repo.Insert(ToNewPart(d));
  const DecodedPart again = PartFromRecord(*repo.Get(record.id, false));
  ASSERT_TRUE(again.weld_part);
  EXPECT_EQ(again.spec, d.spec);
  EXPECT_EQ(WeldDefectsJson(again.weld_part->defects),
            WeldDefectsJson(w.defects));
  EXPECT_EQ(PartJson(*repo.Get(record.id, false))["wall_mm"], 12.0);
}

TEST(PartJson, EachWeldShapeTakesItsWall) {
  // Seed 001's branch weld, stainless, the main pipe's 15 mm wall.
  const json branch = json::parse(R"({
    "name": "branch", "material": "stainless_steel", "wall_mm": 15,
    "shape": {"type": "branch_weld", "r1_mm": 300, "r2_mm": 350,
              "z0k_mm": -800, "gamma_deg": 0},
    "bead": {"cap_width_mm": 24},
    "defects": [
      {"id": "fbh", "type": "flat_bottom_hole", "s_mm": 200, "y_mm": 3,
       "d_mm": 10, "diameter_mm": 2, "tilt_deg": 60},
      {"id": "pores", "type": "porosity", "s_mm": 800, "y_mm": 0, "d_mm": 7,
       "count": 5, "cluster_radius_mm": 1.5}
    ]})");
  const DecodedPart b = DecodePart(branch);
  ASSERT_TRUE(b.weld_part);
  EXPECT_EQ(b.weld_part->material.name, "stainless_steel");
  EXPECT_EQ(b.spec["material"]["shear_m_per_s"], 3100.0);
  EXPECT_EQ(b.spec["defects"][1]["seed"], 1);
  EXPECT_EQ(b.spec["defects"][1]["pore_diameter_mm"], 0.6);
  // Beyond the branch-side fusion line is the branch pipe's bore.
  json bore = branch;
  bore["defects"][0]["y_mm"] = -20;
  EXPECT_EQ(Errors(bore).count("/defects/0/y_mm"), 1u);

  // A longitudinal weld, 400 mm long, a custom material with both
  // velocities: s must lie on the weld.
  json lon = json::parse(R"({
    "name": "seam", "wall_mm": 10,
    "shape": {"type": "pipe_longitudinal_weld", "radius_mm": 150,
              "azimuth_deg": 0, "z_start_mm": 0, "length_mm": 400},
    "material": {"name": "duplex", "longitudinal_m_per_s": 5850,
                 "shear_m_per_s": 3180, "density_kg_per_m3": 7800,
                 "longitudinal_db_per_mm": 0.01, "shear_db_per_mm": 0.02},
    "defects": [{"id": "cap", "type": "notch", "position": "cap",
                 "s_mm": 200, "y_mm": 2, "height_mm": 1}]})");
  const DecodedPart l = DecodePart(lon);
  ASSERT_TRUE(l.weld_part);
  EXPECT_EQ(l.weld_part->material.shear_m_per_s, 3180.0);
  EXPECT_EQ(l.spec["material"]["attenuation_ref_mhz"], 5.0);
  EXPECT_EQ(l.spec["material"]["attenuation_exponent"], 1.0);
  EXPECT_FALSE(std::get<welds::Notch>(l.weld_part->defects[0].kind).root);
  lon["defects"][0]["s_mm"] = 450;
  EXPECT_EQ(Errors(lon).count("/defects/0/s_mm"), 1u);

  // The elbow's wall is a torus (engine/welds/elbow_wall.h): stored with its
  // wall, a defect beyond it refused at its field.
  const json elbow = json::parse(R"({
    "name": "elbow", "material": "steel", "wall_mm": 10,
    "shape": {"type": "elbow_weld", "radius_mm": 100, "bend_radius_mm": 300,
              "z_mm": 0, "bend_azimuth_deg": 90},
    "defects": [{"id": "sdh", "type": "side_drilled_hole", "s_mm": 100,
                 "y_mm": -3, "d_mm": 5}]})");
  const DecodedPart e = DecodePart(elbow);
  ASSERT_TRUE(e.weld_part);
  EXPECT_EQ(e.weld_part->wall_mm, 10.0);
  ASSERT_EQ(e.weld_part->defects.size(), 1u);
  json deep = elbow;
  deep["defects"][0]["d_mm"] = 10.5;
  EXPECT_EQ(Errors(deep).count("/defects/0/d_mm"), 1u);
  // Without its wall an elbow (any weld shape) is still a geometry.
  json elbow_geometry = elbow;
  elbow_geometry.erase("wall_mm");
  elbow_geometry.erase("defects");
  const DecodedPart g = DecodePart(elbow_geometry);
  EXPECT_TRUE(g.weld);
  EXPECT_FALSE(g.weld_part);
}

TEST(PartJson, BadWeldPartMembersNamedByPointer) {
  auto one = [](const std::function<void(json&)>& edit) {
    json body = CircumferentialWeldPart();
    edit(body);
    return Errors(body);
  };
  // Outside the wall: the engine's ValidateDefects at the defect's pointer.
  EXPECT_EQ(one([](json& b) {
              b["defects"][2]["height_mm"] = 7;
            }).count("/defects/2/height_mm"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["defects"][0]["d_mm"] = 11.8;
            }).count("/defects/0/d_mm"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["defects"][0]["d_mm"] = -1;
            }).count("/defects/0/d_mm"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["defects"][1]["id"] = "sdh";
            }).count("/defects/1/id"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["defects"][1]["y_mm"] = 1;
            }).count("/defects/1/y_mm"),
            1u);  // a lack of fusion lies on its fusion face
  EXPECT_EQ(one([](json& b) {
              b["defects"][0]["type"] = "crack";
            }).count("/defects/0/type"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["defects"][0]["s_mm"] = "60";
            }).count("/defects/0/s_mm"),
            1u);
  EXPECT_EQ(one([](json& b) { b["wall_mm"] = 80; }).count("/wall_mm"), 1u);
  EXPECT_EQ(one([](json& b) { b["wall_mm"] = 0; }).count("/wall_mm"), 1u);
  EXPECT_EQ(one([](json& b) { b.erase("wall_mm"); }).count("/wall_mm"), 1u);
  EXPECT_EQ(one([](json& b) {
              b["bead"]["cap_width_mm"] = 10;
            }).count("/bead/cap_width_mm"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["bead"]["bevel_angle_deg"] = 70;
            }).count("/bead/bevel_angle_deg"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["bead"]["haz_width_mm"] = 3;
            }).count("/bead/haz_width_mm"),
            1u);
  EXPECT_EQ(one([](json& b) { b["bead"]["colour"] = 3; }).count("/bead/colour"),
            1u);
  EXPECT_EQ(one([](json& b) { b["haz_mm"] = -1; }).count("/haz_mm"), 1u);
  EXPECT_EQ(one([](json& b) { b["material"] = "pmma"; }).count("/material"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["material"] = {{"name", "x"},
                               {"longitudinal_m_per_s", 5920},
                               {"shear_m_per_s", 4500},
                               {"density_kg_per_m3", 7850},
                               {"longitudinal_db_per_mm", 0},
                               {"shear_db_per_mm", 0}};
            }).count("/material/shear_m_per_s"),
            1u);
  EXPECT_EQ(one([](json& b) {
              b["material"] = {{"name", "x"}};
            }).count("/material/shear_m_per_s"),
            1u);
  auto many = one([](json& b) {
    b["defects"] = json::array();
    for (int i = 0; i < 51; ++i) b["defects"].push_back(b["defects"].size());
  });
  EXPECT_EQ(many.count("/defects"), 1u);
  // The wall members are a weld part's: a plate refuses them.
  json plate = Plate();
  plate["wall_mm"] = 10;
  plate["haz_mm"] = 2;
  auto plate_errors = Errors(plate);
  EXPECT_EQ(plate_errors.count("/wall_mm"), 1u);
  EXPECT_EQ(plate_errors.count("/haz_mm"), 1u);
}

// A weld geometry stored before weld parts had walls (the ultrasound
// library's material object, "defects": []) still reads, as a geometry.
TEST(PartJson, WeldGeometryStoredBeforeWallsStillReads) {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  storage::PartRepository repo(db);
  storage::NewPart old;
  old.name = "w";
  old.shape_type = "pipe_circumferential_weld";
  old.spec_json =
      R"({"defects":[],"material":{"attenuation_db_per_mm":0.004,)"
      R"("attenuation_exponent":1.0,"attenuation_ref_mhz":5.0,)"
      R"("density_kg_per_m3":7850.0,"name":"steel","velocity_m_per_s":5920.0},)"
      R"("name":"w","shape":{"radius_mm":100.0,"type":)"
      R"("pipe_circumferential_weld","z_mm":0.0},"surfaces":[]})";
  const auto record = repo.Insert(old);
  const DecodedPart d = PartFromRecord(*repo.Get(record.id, false));
  ASSERT_TRUE(d.weld);
  EXPECT_FALSE(d.weld_part);
  EXPECT_EQ(
      std::get<welds::CircumferentialWeld>(LoadWeld(db, record.id)).radius_mm,
      100);
  EXPECT_EQ(PartJson(*repo.Get(record.id, false))["material"]["name"], "steel");
}

TEST(PartJson, MeshPartFromBinaryAndAsciiStl) {
  const parts::TriangleMesh panel = Panel(100, 60, 10, 6);
  for (const std::string& stl :
       {parts::EncodeStlBinary(panel), parts::EncodeStlAscii(panel)}) {
    DecodedPart d = DecodeMeshPart(stl, "panel", "4.5", "aluminium");
    ASSERT_TRUE(d.part);
    EXPECT_EQ(d.shape_type, "mesh");
    EXPECT_EQ(d.spec["shape"]["thickness_mm"], 4.5);
    EXPECT_EQ(d.spec["shape"]["facets"], 120);
    EXPECT_EQ(d.spec["shape"]["vertices"], 77);
    ASSERT_EQ(d.spec["surfaces"].size(), 1u);
    const json& s = d.spec["surfaces"][0];
    EXPECT_EQ(s["name"], "mesh");
    EXPECT_EQ(s["wall_thickness_mm"], 4.5);
    // Principal-axes chart about the centroid: u along the 100 mm side.
    EXPECT_NEAR(s["u_mm"][0].get<double>(), -50, 1e-6);
    EXPECT_NEAR(s["u_mm"][1].get<double>(), 50, 1e-6);
    EXPECT_NEAR(s["v_mm"][0].get<double>(), -30, 1e-6);
    EXPECT_NEAR(s["v_mm"][1].get<double>(), 30, 1e-6);
    EXPECT_EQ(d.spec["material"]["name"], "aluminium");
  }
}

std::map<std::string, std::string> MeshErrors(
    const std::string& stl, std::optional<std::string> name,
    std::optional<std::string> thickness, std::optional<std::string> material) {
  try {
    DecodeMeshPart(stl, name, thickness, material);
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    std::map<std::string, std::string> out;
    for (const auto& f : e.errors()) out[f.pointer] = f.message;
    return out;
  }
  ADD_FAILURE() << "decoded without error";
  return {};
}

TEST(PartJson, MeshUploadErrorsNameQueryAndBody) {
  std::string stl = parts::EncodeStlBinary(Panel(100, 60, 2, 2));
  auto errors = MeshErrors(stl, std::nullopt, "abc", "unobtainium");
  EXPECT_EQ(errors.count("/query/name"), 1u);
  EXPECT_EQ(errors.count("/query/thickness_mm"), 1u);
  ASSERT_EQ(errors.count("/query/material"), 1u);
  EXPECT_NE(errors["/query/material"].find("pmma"), std::string::npos);
  for (const char* bad : {"0", "-1", "nan", "inf", "1e308", "5mm", ""}) {
    EXPECT_EQ(MeshErrors(stl, "p", bad, "pmma").count("/query/thickness_mm"),
              1u)
        << bad;
  }
  EXPECT_EQ(
      MeshErrors(stl, "p", std::nullopt, "pmma").count("/query/thickness_mm"),
      1u);
  EXPECT_EQ(MeshErrors(stl, std::string("\xff\xfe"), "5", "pmma")
                .count("/query/name"),
            1u);
  // A binary file whose facet count lies about its size.
  std::string lying = stl;
  lying[80] = static_cast<char>(lying[80] + 5);
  errors = MeshErrors(lying, "p", "5", "pmma");
  ASSERT_EQ(errors.count("/body"), 1u);
  EXPECT_NE(errors["/body"].find("facets"), std::string::npos);
  EXPECT_EQ(MeshErrors(stl.substr(0, 100), "p", "5", "pmma").count("/body"),
            1u);
  EXPECT_EQ(MeshErrors("solid x\nfacet normal 0 0 1\n", "p", "5", "pmma")
                .count("/body"),
            1u);
}

storage::PartRecord StoreAndReload(storage::Database& db, const DecodedPart& d,
                                   std::string_view mesh = {}) {
  storage::PartRepository repo(db);
  auto record = repo.Insert(ToNewPart(d, mesh));
  return *repo.Get(record.id, /*with_mesh=*/true);
}

// The flat panel 100 × 60 at z = 0 (+z the scanned side): its chart is
// u = x − 50, v = y − 30. Defects on it by chart coordinates or as points of
// W in its 4 mm wall.
TEST(PartJson, MeshPartDefectsOnTheChartOrAsAPointInTheWall) {
  const std::string stl = parts::EncodeStlBinary(Panel(100, 60, 10, 6));
  const json defects = json::parse(R"([
    {"type": "disc", "surface": "mesh", "center_mm": [10, 5], "diameter_mm": 6, "depth_mm": 1, "transmission": 0},
    {"type": "disc", "surface": "mesh", "position_W_mm": [70, 40, -1.5], "diameter_mm": 6, "transmission": 0.2},
    {"type": "flat_bottom_hole", "surface": "mesh", "position_W_mm": [30, 20, -2], "diameter_mm": 3}])");
  DecodedPart d = DecodeMeshPart(stl, "panel", "4", "gfrp", defects.dump());
  ASSERT_TRUE(d.part);
  ASSERT_EQ(d.part->defects().size(), 3u);
  const json& out = d.spec["defects"];
  EXPECT_EQ(out[0]["center_mm"], json({10.0, 5.0}));
  EXPECT_NEAR(out[1]["center_mm"][0].get<double>(), 20, 1e-9);
  EXPECT_NEAR(out[1]["center_mm"][1].get<double>(), 10, 1e-9);
  EXPECT_NEAR(out[1]["depth_mm"].get<double>(), 1.5, 1e-9);
  EXPECT_EQ(out[1]["transmission"], 0.2);
  EXPECT_FALSE(out[1].contains("position_W_mm"));
  EXPECT_NEAR(out[2]["center_mm"][0].get<double>(), -20, 1e-9);
  EXPECT_NEAR(out[2]["center_mm"][1].get<double>(), -10, 1e-9);
  EXPECT_NEAR(out[2]["depth_mm"].get<double>(), 2, 1e-9);
  // Located in W where they were given.
  const std::vector<parts::DefectLocation> near =
      d.part->DefectsNearUv("mesh", 20, 10, 0.1);
  ASSERT_EQ(near.size(), 1u);
  EXPECT_NEAR((near[0].center_W - Eigen::Vector3d(70, 40, 0)).norm(), 0, 1e-9);
  // Stored and read back: the same defects.
  storage::Database db = storage::OpenAndMigrate(":memory:");
  DecodedPart again = PartFromRecord(StoreAndReload(db, d, stl));
  ASSERT_TRUE(again.part);
  EXPECT_EQ(again.spec["defects"], d.spec["defects"]);
}

std::map<std::string, std::string> MeshDefectErrors(
    const std::string& stl, const std::string& defects) {
  try {
    DecodeMeshPart(stl, "p", "4", "pmma", defects);
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    std::map<std::string, std::string> out;
    for (const auto& f : e.errors()) out[f.pointer] = f.message;
    return out;
  }
  ADD_FAILURE() << "decoded without error: " << defects;
  return {};
}

TEST(PartJson, MeshDefectProblemsNameTheirPointers) {
  parts::TriangleMesh panel = Panel(100, 60, 10, 6);
  // A hole of one cell at x ∈ [50, 60], y ∈ [30, 40] (chart (0..10, 0..10)).
  const int cell = 3 * 10 + 5;
  panel.triangles.erase(panel.triangles.begin() + 2 * cell,
                        panel.triangles.begin() + 2 * cell + 2);
  const std::string stl = parts::EncodeStlBinary(panel);
  const std::string disc =
      R"({"type": "disc", "surface": "mesh", "diameter_mm": 4, "transmission": 0, )";
  const std::map<std::string, std::string> cases = {
      // Beside the patch, above the surface, behind the wall.
      {disc + R"("position_W_mm": [200, 40, -1]})", "/0/position_W_mm"},
      {disc + R"("position_W_mm": [70, 40, 3]})", "/0/position_W_mm"},
      {disc + R"("position_W_mm": [70, 40, -10]})", "/0/position_W_mm"},
      {disc + R"("position_W_mm": [70, 40, -1], "center_mm": [1, 1]})",
       "/0/position_W_mm"},
      {disc + R"("position_W_mm": [70, 40, -1], "depth_mm": 1})",
       "/0/depth_mm"},
      {disc + R"("position_W_mm": [70, 40]})", "/0/position_W_mm"},
      {disc + R"("position_W_mm": [70, 40, "x"]})", "/0/position_W_mm/2"},
      // On the chart: beyond its bounds, in the hole, on no such surface.
      {disc + R"("center_mm": [49, 0], "depth_mm": 1})", "/0/center_mm"},
      {disc + R"("center_mm": [5, 5], "depth_mm": 1})", "/0/center_mm"},
      {R"({"type": "disc", "surface": "top", "center_mm": [1, 1], "diameter_mm": 4})",
       "/0/surface"},
  };
  for (const auto& [defect, pointer] : cases) {
    const auto errors = MeshDefectErrors(stl, "[" + defect + "]");
    EXPECT_EQ(errors.count("/query/defects" + pointer), 1u)
        << defect << " → " << ::testing::PrintToString(errors);
  }
  EXPECT_EQ(MeshDefectErrors(stl, "[{").count("/query/defects"), 1u);
  EXPECT_EQ(
      MeshDefectErrors(stl, R"({"type": "disc"})").count("/query/defects"), 1u);
  // Not on a parametric part.
  json plate = Plate();
  plate["defects"] = json::parse(R"([{"type": "disc", "surface": "top",
      "position_W_mm": [1, 1, -1], "diameter_mm": 4}])");
  EXPECT_EQ(Errors(plate).count("/defects/0/position_W_mm"), 1u);
}

TEST(PartJson, PartFromRecordReproducesTheSurfaces) {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  for (const json& body : {PaperBox(), PaperTube(), Plate()}) {
    DecodedPart d = DecodePart(body);
    storage::PartRecord record = StoreAndReload(db, d);
    EXPECT_EQ(record.shape_type, d.shape_type);
    EXPECT_EQ(record.name, d.name);
    DecodedPart again = PartFromRecord(record);
    ASSERT_TRUE(again.part);
    EXPECT_EQ(again.spec, d.spec);
    EXPECT_EQ(SurfacesJson(*again.part), d.spec["surfaces"]);
    ASSERT_EQ(again.part->defects().size(), d.part->defects().size());
    for (size_t i = 0; i < d.part->defects().size(); ++i) {
      EXPECT_EQ(again.part->defects()[i].center_mm,
                d.part->defects()[i].center_mm);
      EXPECT_EQ(again.part->defects()[i].vertices_mm,
                d.part->defects()[i].vertices_mm);
    }
    json resource = PartJson(record);
    EXPECT_EQ(resource["id"], record.id);
    EXPECT_EQ(resource["surfaces"], d.spec["surfaces"]);
    EXPECT_FALSE(resource["created_at"].get<std::string>().empty());
  }
  // A mesh part is re-parsed from its stored bytes.
  std::string stl = parts::EncodeStlAscii(Panel(80, 40, 4, 4));
  DecodedPart mesh = DecodeMeshPart(stl, "panel", "3", "pmma");
  storage::PartRecord record = StoreAndReload(db, mesh, stl);
  EXPECT_TRUE(record.has_mesh);
  EXPECT_EQ(record.mesh_bytes, static_cast<int64_t>(stl.size()));
  DecodedPart again = PartFromRecord(record);
  ASSERT_TRUE(again.part);
  EXPECT_EQ(SurfacesJson(*again.part), mesh.spec["surfaces"]);
  EXPECT_EQ(PartJson(record)["mesh_bytes"], stl.size());
}

TEST(PartJson, LoadPartByIdAndItsFailures) {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  auto box = StoreAndReload(db, DecodePart(PaperBox()));
  auto part = LoadPart(db, box.id);
  ASSERT_TRUE(part);
  EXPECT_EQ(part->name(), "PMMA box");
  EXPECT_EQ(part->GetSurface("x+").bounds().u_max_mm, 500);

  try {
    LoadPart(db, "' OR '1'='1");
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 404);
  }
  json weld = {{"name", "w"},
               {"shape",
                {{"type", "pipe_circumferential_weld"},
                 {"radius_mm", 100},
                 {"z_mm", 0}}},
               {"material", "steel"}};
  auto weld_record = StoreAndReload(db, DecodePart(weld));
  try {
    LoadPart(db, weld_record.id);
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    ASSERT_EQ(e.errors().size(), 1u);
    EXPECT_EQ(e.errors()[0].pointer, "/part_id");
  }
  EXPECT_EQ(std::get<welds::CircumferentialWeld>(LoadWeld(db, weld_record.id))
                .radius_mm,
            100);
  try {
    LoadWeld(db, box.id, "/weld/part_id");
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(e.errors()[0].pointer, "/weld/part_id");
  }
  // A stored spec that no longer builds is a 422 naming the reference.
  storage::PartRecord broken = box;
  broken.spec_json = R"({"name":"x","shape":{"type":"plate"}})";
  try {
    PartFromRecord(broken, "/part");
    FAIL();
  } catch (const ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_EQ(e.errors()[0].pointer, "/part");
  }
  broken.spec_json = "not json";
  EXPECT_THROW(PartFromRecord(broken), ApiError);
}

}  // namespace
}  // namespace utcell::api
