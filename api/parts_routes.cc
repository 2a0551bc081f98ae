#include "api/parts_routes.h"

#include <map>
#include <string>
#include <vector>

#include "api/openapi.h"
#include "api/pagination.h"
#include "api/part_json.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "storage/database.h"
#include "storage/part_repository.h"

namespace utcell::api {

namespace {

using nlohmann::json;

// STL has no registered type everyone agrees on: model/stl is the IANA one,
// the others are what CAD tools and curl users send.
const std::vector<std::string> kStlTypes = {"model/stl",
                                            "model/x.stl-binary",
                                            "model/x.stl-ascii",
                                            "application/sla",
                                            "application/vnd.ms-pki.stl",
                                            "application/octet-stream"};

bool IsStlType(const std::string& media) {
  for (const auto& t : kStlTypes) {
    if (media == t) return true;
  }
  return false;
}

const json kUv = {{"type", "array"},
                  {"items", {{"type", "number"}}},
                  {"minItems", 2},
                  {"maxItems", 2},
                  {"description", "[u, v] on the surface (mm)"},
                  {"x-unit", "mm"}};

// A material's quantities, with `name`'s schema: the request's material
// object and the part's resolved material have the same members.
json MaterialProperties(json name) {
  return {{"name", std::move(name)},
          {"velocity_m_per_s",
           schema::Number("Longitudinal sound velocity", "m/s")},
          {"density_kg_per_m3", schema::Number("Density", "kg/m³")},
          {"attenuation_db_per_mm",
           schema::Number("Attenuation at attenuation_ref_mhz", "dB/mm")},
          {"attenuation_ref_mhz",
           schema::Number("Frequency of the attenuation", "MHz")},
          {"attenuation_exponent",
           schema::Number("Exponent of the attenuation's frequency law")}};
}

// A weld part's wall material (engine/welds/weld_part.h WallMaterial): both
// bulk waves.
json WallMaterialProperties(json name) {
  using schema::Number;
  return {
      {"name", std::move(name)},
      {"longitudinal_m_per_s", Number("Longitudinal sound velocity", "m/s")},
      {"shear_m_per_s",
       Number("Shear sound velocity (below longitudinal/√2)", "m/s")},
      {"density_kg_per_m3", Number("Density", "kg/m³")},
      {"longitudinal_db_per_mm",
       Number("Longitudinal attenuation at attenuation_ref_mhz", "dB/mm")},
      {"shear_db_per_mm",
       Number("Shear attenuation at attenuation_ref_mhz", "dB/mm")},
      {"attenuation_ref_mhz",
       Number("Frequency of the attenuations (default 5)", "MHz")},
      {"attenuation_exponent",
       Number("Exponent of the attenuations' frequency law (default 1)")}};
}

const json kWallMaterialSchema = {
    {"type", "object"},
    {"description",
     "weld parts with wall_mm: a wall material (or its name, steel or "
     "stainless_steel)"},
    {"required",
     {"name", "longitudinal_m_per_s", "shear_m_per_s", "density_kg_per_m3",
      "longitudinal_db_per_mm", "shear_db_per_mm"}},
    {"additionalProperties", false},
    {"properties", WallMaterialProperties({{"type", "string"}})}};

const json kMaterialSchema = {
    {"oneOf",
     {{{"type", "string"},
       {"description",
        "a library material name (a weld part with wall_mm: steel or "
        "stainless_steel)"}},
      {{"type", "object"},
       {"required",
        {"name", "velocity_m_per_s", "density_kg_per_m3",
         "attenuation_db_per_mm", "attenuation_ref_mhz"}},
       {"additionalProperties", false},
       {"properties", MaterialProperties({{"type", "string"}})}},
      kWallMaterialSchema}}};

// A defect of a weld part, in weld coordinates (docs/weld-inspection.md).
json WeldDefectSchema() {
  using schema::Number;
  return schema::Object(
      {{"id", schema::String("Unique in the part")},
       {"type",
        schema::Enum("The defect", {"side_drilled_hole", "flat_bottom_hole",
                                    "notch", "lack_of_fusion", "porosity"})},
       {"s_mm",
        Number("Position along the weld: arc length on the outer surface",
               "mm")},
       {"y_mm",
        Number("Offset from the weld centre line (not lack_of_fusion)", "mm")},
       {"d_mm", Number("Depth below the outer surface (not notch)", "mm")},
       {"diameter_mm",
        Number("side_drilled_hole (2.4), flat_bottom_hole (3)", "mm")},
       {"length_mm",
        Number("side_drilled_hole, notch, lack_of_fusion: along the weld (10)",
               "mm")},
       {"tilt_deg", Number("flat_bottom_hole: its normal's tilt (60)", "deg")},
       {"position", schema::Enum("notch: breaks the root (default) or the "
                                 "cap",
                                 {"root", "cap"})},
       {"height_mm",
        Number("notch (1, at most half the wall), lack_of_fusion (2)", "mm")},
       {"side", schema::Integer("lack_of_fusion: the fusion face, 1 or -1",
                                {.min = -1, .max = 1})},
       {"count", schema::Integer("porosity: pores (8)", {.min = 1})},
       {"pore_diameter_mm", Number("porosity: each pore (0.6)", "mm")},
       {"cluster_radius_mm", Number("porosity: the cluster (2)", "mm")},
       {"seed", schema::Integer("porosity: places the pores (1)", {.min = 0})}},
      {"id", "type", "s_mm"},
      "weld parts: a defect in weld coordinates, inside the wall");
}

json WeldBeadSchema() {
  using schema::Number;
  return schema::Object(
      {{"cap_width_mm", Number("Cap width (20)", "mm")},
       {"root_width_mm", Number("Root gap (2)", "mm")},
       {"bevel_angle_deg",
        Number("Bevel angle from the wall normal (30)", "deg")},
       {"reinforcement_mm", Number("Cap reinforcement (2)", "mm")}},
      {}, "weld parts: the single-V bead");
}

const json kWallSchema = schema::Number(
    "weld parts: the wall thickness the probe rides on (a branch weld's main "
    "pipe); with it the part takes bead, haz_mm, defects in weld coordinates "
    "and a wall material",
    "mm", {.exclusive_min = 0});
const json kHazSchema =
    schema::Number("weld parts: heat-affected zone beyond each fusion line (3)",
                   "mm", {.min = 0});

const json kDefectSchema = {
    {"type", "object"},
    {"required", {"type", "surface"}},
    {"properties",
     {{"type", {{"enum", {"disc", "polygon", "flat_bottom_hole"}}}},
      {"surface", {{"type", "string"}}},
      {"center_mm", kUv},
      {"position_W_mm",
       {{"type", "array"},
        {"items", {{"type", "number"}}},
        {"minItems", 3},
        {"maxItems", 3},
        {"description",
         "mesh parts, disc and flat_bottom_hole, instead of center_mm and "
         "depth_mm: a point [x, y, z] of W in the wall (within 0.5 mm of the "
         "normal through its nearest surface point, 0 to thickness_mm below "
         "the surface); stored as the center_mm and depth_mm it projects "
         "to"},
        {"x-unit", "mm"}}},
      {"diameter_mm", schema::Number("disc, flat_bottom_hole: diameter", "mm",
                                     {.exclusive_min = 0})},
      {"vertices_mm",
       {{"type", "array"},
        {"items", kUv},
        {"minItems", 3},
        {"maxItems", kMaxPolygonVertices},
        {"description", "polygon: its vertices [u, v] (mm)"},
        {"x-unit", "mm"}}},
      {"depth_mm", schema::Number("Depth from the scanned surface into the "
                                  "wall",
                                  "mm", {.min = 0})},
      {"transmission", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}}}}};

// A plain part's defect or a weld part's.
const json kAnyDefectSchema = {{"oneOf", {kDefectSchema, WeldDefectSchema()}}};

/// Every shape's fields in one object; which apply depends on `type`.
json ShapeSchema(std::vector<std::string> types, const std::string& what) {
  using schema::Number;
  return schema::Object(
      {{"type", schema::Enum("The shape", types)},
       {"length_mm", Number("plate: along W x; box: along x; tube and "
                            "pipe_longitudinal_weld: along the axis",
                            "mm")},
       {"width_mm", Number("plate, box: along y", "mm")},
       {"height_mm", Number("box: along z", "mm")},
       {"thickness_mm", Number("Wall thickness", "mm")},
       {"outer_diameter_mm", Number("tube: outer diameter", "mm")},
       {"open_ends", schema::Integer("tube: open ends, 1 or 2 (default 2)",
                                     {.min = 1, .max = 2})},
       {"radius_mm", Number("weld shapes: pipe radius", "mm")},
       {"z_mm", Number("weld shapes: axial position", "mm")},
       {"azimuth_deg", Number("pipe_longitudinal_weld: azimuth", "deg")},
       {"z_start_mm", Number("pipe_longitudinal_weld: start along z", "mm")},
       {"bend_radius_mm", Number("elbow_weld: bend radius", "mm")},
       {"bend_azimuth_deg", Number("elbow_weld: bend azimuth", "deg")},
       {"r1_mm", Number("branch_weld: main pipe radius", "mm")},
       {"r2_mm", Number("branch_weld: branch pipe radius", "mm")},
       {"z0k_mm", Number("branch_weld: branch position along z", "mm")},
       {"gamma_deg", Number("branch_weld: branch angle", "deg")},
       {"facets", schema::Integer("mesh: triangle count")},
       {"vertices", schema::Integer("mesh: vertex count")},
       {"solid_name", schema::String("mesh: the STL solid's name")}},
      {"type"}, what);
}

const json kPartRequestSchema = {
    {"type", "object"},
    {"required", {"name", "shape", "material"}},
    {"additionalProperties", false},
    {"properties",
     {{"name", {{"type", "string"}, {"maxLength", kMaxPartNameBytes}}},
      {"shape",
       ShapeSchema(PartShapeTypes(),
                   "plate: length_mm, width_mm, thickness_mm; "
                   "semi_enclosed_box: length_mm, width_mm, height_mm, "
                   "thickness_mm; tube: outer_diameter_mm, thickness_mm, "
                   "length_mm, open_ends (1|2); pipe_circumferential_weld: "
                   "radius_mm, z_mm; pipe_longitudinal_weld: radius_mm, "
                   "azimuth_deg, z_start_mm, length_mm; elbow_weld: "
                   "radius_mm, bend_radius_mm, z_mm, bend_azimuth_deg; "
                   "branch_weld: r1_mm, r2_mm, z0k_mm, gamma_deg")},
      {"material", kMaterialSchema},
      {"defects",
       {{"type", "array"},
        {"items", kAnyDefectSchema},
        {"maxItems", kMaxDefects}}},
      {"wall_mm", kWallSchema},
      {"bead", WeldBeadSchema()},
      {"haz_mm", kHazSchema}}}};

std::vector<std::string> MeshAndShapeTypes() {
  std::vector<std::string> types = PartShapeTypes();
  types.push_back("mesh");
  return types;
}

const json kResolvedMaterialSchema =
    schema::Object(MaterialProperties(schema::String("The material's name")),
                   {"name", "velocity_m_per_s", "density_kg_per_m3",
                    "attenuation_db_per_mm", "attenuation_ref_mhz"},
                   "The material, resolved from the library");

// The example part: the PMMA box of seed 000 §5.2 with a 5 mm disc on the
// scanned wall (the example job scans around it).
const json kPartExample = {{"name", "PMMA box"},
                           {"material", "pmma"},
                           {"shape",
                            {{"type", "semi_enclosed_box"},
                             {"length_mm", 520},
                             {"width_mm", 500},
                             {"height_mm", 400},
                             {"thickness_mm", 12}}},
                           {"defects",
                            {{{"type", "disc"},
                              {"surface", "x+"},
                              {"center_mm", {200, 200}},
                              {"diameter_mm", 5},
                              {"depth_mm", 0},
                              {"transmission", 0}}}}};

// A 100 × 100 mm square of two facets, ASCII STL.
const char* const kStlExample =
    "solid square\n"
    " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 100 0 0\n"
    "   vertex 100 100 0\n  endloop\n endfacet\n"
    " facet normal 0 0 1\n  outer loop\n   vertex 0 0 0\n   vertex 100 100 0\n"
    "   vertex 0 100 0\n  endloop\n endfacet\n"
    "endsolid square\n";

const json kPartSchema = {
    {"type", "object"},
    {"required",
     {"id", "name", "shape", "material", "defects", "surfaces", "created_at"}},
    {"properties",
     {{"id", {{"type", "string"}}},
      {"name", {{"type", "string"}}},
      {"shape", ShapeSchema(MeshAndShapeTypes(),
                            "The shape as stored, every default filled in")},
      {"material",
       {{"oneOf",
         {kResolvedMaterialSchema,
          schema::Object(
              WallMaterialProperties(schema::String("The material's name")),
              {"name", "longitudinal_m_per_s", "shear_m_per_s",
               "density_kg_per_m3", "longitudinal_db_per_mm", "shear_db_per_mm",
               "attenuation_ref_mhz", "attenuation_exponent"},
              "A weld part's wall material, resolved")}}}},
      {"defects", {{"type", "array"}, {"items", kAnyDefectSchema}}},
      {"wall_mm", kWallSchema},
      {"bead", WeldBeadSchema()},
      {"haz_mm", kHazSchema},
      {"surfaces",
       {{"type", "array"},
        {"items",
         {{"type", "object"},
          {"properties",
           {{"name", {{"type", "string"}}},
            {"u_mm", schema::Vector(2, "[min, max] of u", "mm")},
            {"v_mm", schema::Vector(2, "[min, max] of v", "mm")},
            {"v_periodic", {{"type", "boolean"}}},
            {"wall_thickness_mm",
             schema::Number("Wall thickness behind the surface", "mm")}}}}}}},
      {"mesh_bytes", {{"type", "integer"}}},
      {"created_at", {{"type", "string"}}}}}};

Response Created(const storage::PartRecord& record) {
  Response r = Response::Json(201, PartJson(record));
  r.With("Location", "/api/v1/parts/" + record.id);
  return r;
}

// POST /api/v1/parts takes a JSON description or an STL upload.
std::vector<std::pair<std::string, json>> PartRequestTypes() {
  std::vector<std::pair<std::string, json>> types = {
      {"application/json", kPartRequestSchema}};
  for (const auto& t : kStlTypes) {
    types.emplace_back(
        t, json{{"type", "string"},
                {"format", "binary"},
                {"description",
                 "binary or ASCII STL of a mesh part (with the query "
                 "parameters name, thickness_mm, material); at most " +
                     std::to_string(kMaxStlFacets) + " facets"}});
  }
  return types;
}

std::map<std::string, json> PartRequestExamples() {
  std::map<std::string, json> examples = {{"application/json", kPartExample}};
  for (const auto& t : kStlTypes) examples[t] = kStlExample;
  return examples;
}

/// POST /api/v1/parts
RouteDoc CreatePartDoc() {
  return {
      .summary = "Create a part from a JSON description or an STL upload",
      .tag = "parts",
      .query = {{"name", "string", "STL upload only: the part's name", false,
                 "square"},
                {"thickness_mm", "number",
                 "STL upload only: wall thickness behind the surface (mm)",
                 false, 5},
                {"material", "string",
                 "STL upload only: a library material name", false, "pmma"},
                {"defects", "string",
                 "STL upload only, optional: the part's defects, a "
                 "URL-encoded JSON array of defects on surface \"mesh\" (its "
                 "(u, v) chart: center_mm, vertices_mm), or discs and "
                 "flat-bottom holes at a point of W in the wall "
                 "(position_W_mm, projected onto the surface; its depth is "
                 "the point's)",
                 false,
                 "[{\"type\":\"disc\",\"surface\":\"mesh\",\"center_mm\":"
                 "[0,0],\"diameter_mm\":10,\"depth_mm\":2,"
                 "\"transmission\":0}]"}},
      .request = PartRequestTypes(),
      .request_examples = PartRequestExamples(),
      .responses = {{201, "Created; Location names the part",
                     "application/json", kPartSchema},
                    {413, "The upload exceeds the body limit",
                     "application/problem+json"},
                    {415, "Neither JSON nor STL", "application/problem+json"},
                    {422,
                     "Invalid part: every problem with its JSON pointer "
                     "(/query/... and /body for uploads)",
                     "application/problem+json"}}};
}

Response CreatePart(ApiContext& context, Request& request) {
  const std::string media = request.MediaType();
  if (request.body.size() > context.limits.max_body_bytes) {
    throw ApiError::PayloadTooLarge(
        "the body has " + std::to_string(request.body.size()) +
        " bytes; at most " + std::to_string(context.limits.max_body_bytes) +
        " are accepted");
  }
  DecodedPart part;
  std::string_view mesh_bytes;
  if (IsStlType(media)) {
    RejectQuery(request, {"name", "thickness_mm", "material", "defects"},
                "is not a parameter of an STL upload (name, "
                "thickness_mm, material, defects)");
    if (request.body.empty()) {
      throw ApiError::BadRequest(
          "the request body is empty; send the STL file");
    }
    part = DecodeMeshPart(request.body, request.Query("name"),
                          request.Query("thickness_mm"),
                          request.Query("material"), request.Query("defects"));
    mesh_bytes = request.body;
  } else if (media == "application/json" || media.ends_with("+json")) {
    RejectQuery(request, {},
                "query parameters are only for STL uploads; put the "
                "part in the JSON body");
    part = DecodePart(ParseJsonBody(request));
  } else {
    std::vector<std::string> accepted = {"application/json"};
    accepted.insert(accepted.end(), kStlTypes.begin(), kStlTypes.end());
    throw ApiError::UnsupportedMediaType(media, accepted);
  }
  storage::PartRepository parts(context.database());
  return Created(parts.Insert(ToNewPart(part, mesh_bytes)));
}

/// GET /api/v1/parts
RouteDoc ListPartsDoc() {
  return {.summary = "List parts, newest first",
          .tag = "parts",
          .query = PageQueryParams(),
          .responses = {{200, "A page of parts", "application/json",
                         PageSchema(kPartSchema)}}};
}

Response ListParts(ApiContext& context, Request& request) {
  // Unknown parameters: refused by the router (RouteDoc::query).
  const PageQuery query = ParsePageQuery(request);
  storage::PartRepository parts(context.database());
  auto page = parts.List(query.limit, query.cursor);
  json items = json::array();
  for (const auto& part : page.items) items.push_back(PartJson(part));
  return Response::Json(200, PageJson(std::move(items), page.next_cursor));
}

/// GET /api/v1/parts/{id}
RouteDoc GetPartDoc() {
  return {
      .summary = "A part: shape, resolved material, defects and surfaces",
      .tag = "parts",
      .responses = {{200, "The part", "application/json", kPartSchema},
                    {404, "No part with this id", "application/problem+json"}}};
}

Response GetPart(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::PartRepository parts(context.database());
  auto record = parts.Get(id, /*with_mesh=*/false);
  if (!record) throw ApiError::NotFound("no part with id '" + id + "'");
  return Response::Json(200, PartJson(*record));
}

/// DELETE /api/v1/parts/{id}
RouteDoc DeletePartDoc() {
  return {
      .summary = "Delete a part (finished jobs keep their results)",
      .tag = "parts",
      .responses = {{204, "Deleted", ""},
                    {404, "No part with this id", "application/problem+json"},
                    {409,
                     "A queued or running job uses the part, or a cell "
                     "version holds it as an obstacle",
                     "application/problem+json"}}};
}

Response DeletePart(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::PartRepository parts(context.database());
  std::string cell;
  switch (parts.Delete(id, &cell)) {
    case storage::PartDeleteResult::kNotFound:
      throw ApiError::NotFound("no part with id '" + id + "'");
    case storage::PartDeleteResult::kInUse:
      throw ApiError::Conflict(
          "part '" + id +
          "' is used by a queued or running job; cancel the job or "
          "wait until it ends");
    case storage::PartDeleteResult::kCellObstacle:
      throw ApiError::Conflict("part '" + id + "' is a mesh obstacle of cell " +
                               cell + "; delete the cell first");
    case storage::PartDeleteResult::kDeleted:
      break;
  }
  context.database().IncrementalVacuum();
  Response r;
  r.status = 204;
  r.content_type = "application/json";
  return r;
}

}  // namespace

void RegisterPartRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"POST", "/api/v1/parts", CreatePartDoc(), CreatePart},
                {"GET", "/api/v1/parts", ListPartsDoc(), ListParts},
                {"GET", "/api/v1/parts/{id}", GetPartDoc(), GetPart},
                {"DELETE", "/api/v1/parts/{id}", DeletePartDoc(), DeletePart},
            });
}

}  // namespace utcell::api
