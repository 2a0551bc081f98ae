#include "api/parts_routes.h"

#include <string>
#include <vector>

#include "api/part_json.h"
#include "api/validate.h"
#include "storage/database.h"
#include "storage/ids.h"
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
                  {"maxItems", 2}};

const json kMaterialSchema = {
    {"oneOf",
     {{{"type", "string"}, {"description", "a library material name"}},
      {{"type", "object"},
       {"required",
        {"name", "velocity_m_per_s", "density_kg_per_m3",
         "attenuation_db_per_mm", "attenuation_ref_mhz"}},
       {"additionalProperties", false},
       {"properties",
        {{"name", {{"type", "string"}}},
         {"velocity_m_per_s", {{"type", "number"}}},
         {"density_kg_per_m3", {{"type", "number"}}},
         {"attenuation_db_per_mm", {{"type", "number"}}},
         {"attenuation_ref_mhz", {{"type", "number"}}},
         {"attenuation_exponent", {{"type", "number"}}}}}}}}};

const json kDefectSchema = {
    {"type", "object"},
    {"required", {"type", "surface"}},
    {"properties",
     {{"type", {{"enum", {"disc", "polygon", "flat_bottom_hole"}}}},
      {"surface", {{"type", "string"}}},
      {"center_mm", kUv},
      {"diameter_mm", {{"type", "number"}, {"exclusiveMinimum", 0}}},
      {"vertices_mm",
       {{"type", "array"},
        {"items", kUv},
        {"minItems", 3},
        {"maxItems", kMaxPolygonVertices}}},
      {"depth_mm", {{"type", "number"}, {"minimum", 0}}},
      {"transmission", {{"type", "number"}, {"minimum", 0}, {"maximum", 1}}}}}};

const json kPartRequestSchema = {
    {"type", "object"},
    {"required", {"name", "shape", "material"}},
    {"additionalProperties", false},
    {"properties",
     {{"name", {{"type", "string"}, {"maxLength", kMaxPartNameBytes}}},
      {"shape",
       {{"type", "object"},
        {"required", {"type"}},
        {"description",
         "plate: length_mm, width_mm, thickness_mm; semi_enclosed_box: "
         "length_mm, width_mm, height_mm, thickness_mm; tube: "
         "outer_diameter_mm, thickness_mm, length_mm, open_ends (1|2); "
         "pipe_circumferential_weld: radius_mm, z_mm; pipe_longitudinal_weld: "
         "radius_mm, azimuth_deg, z_start_mm, length_mm; elbow_weld: "
         "radius_mm, bend_radius_mm, z_mm, bend_azimuth_deg; branch_weld: "
         "r1_mm, r2_mm, z0k_mm, gamma_deg"},
        {"properties", {{"type", {{"enum", PartShapeTypes()}}}}}}},
      {"material", kMaterialSchema},
      {"defects",
       {{"type", "array"},
        {"items", kDefectSchema},
        {"maxItems", kMaxDefects}}}}}};

const json kPartSchema = {
    {"type", "object"},
    {"required",
     {"id", "name", "shape", "material", "defects", "surfaces", "created_at"}},
    {"properties",
     {{"id", {{"type", "string"}}},
      {"name", {{"type", "string"}}},
      {"shape", {{"type", "object"}}},
      {"material", {{"type", "object"}}},
      {"defects", {{"type", "array"}, {"items", kDefectSchema}}},
      {"surfaces",
       {{"type", "array"},
        {"items",
         {{"type", "object"},
          {"properties",
           {{"name", {{"type", "string"}}},
            {"u_mm", kUv},
            {"v_mm", kUv},
            {"v_periodic", {{"type", "boolean"}}},
            {"wall_thickness_mm", {{"type", "number"}}}}}}}}},
      {"mesh_bytes", {{"type", "integer"}}},
      {"created_at", {{"type", "string"}}}}}};

Response Created(const storage::PartRecord& record) {
  Response r = Response::Json(201, PartJson(record));
  r.With("Location", "/api/v1/parts/" + record.id);
  return r;
}

}  // namespace

void RegisterPartRoutes(Router& router, ApiContext& context) {
  std::vector<std::pair<std::string, json>> request_types = {
      {"application/json", kPartRequestSchema}};
  for (const auto& t : kStlTypes) {
    request_types.emplace_back(
        t, json{{"type", "string"},
                {"format", "binary"},
                {"description",
                 "binary or ASCII STL of a mesh part (with the query "
                 "parameters name, thickness_mm, material); at most " +
                     std::to_string(kMaxStlFacets) + " facets"}});
  }
  router.Add(
      "POST", "/api/v1/parts",
      {.summary = "Create a part from a JSON description or an STL upload",
       .tag = "parts",
       .query = {{"name", "string", "STL upload only: the part's name"},
                 {"thickness_mm", "number",
                  "STL upload only: wall thickness behind the surface, mm"},
                 {"material", "string",
                  "STL upload only: a library material name"}},
       .request = request_types,
       .responses = {{201, "Created; Location names the part",
                      "application/json", kPartSchema},
                     {413, "The upload exceeds the body limit",
                      "application/problem+json"},
                     {415, "Neither JSON nor STL", "application/problem+json"},
                     {422,
                      "Invalid part: every problem with its JSON pointer "
                      "(/query/... and /body for uploads)",
                      "application/problem+json"}}},
      [&context](Request& request) {
        const std::string media = request.MediaType();
        if (request.body.size() > context.limits.max_body_bytes) {
          throw ApiError::PayloadTooLarge(
              "the body has " + std::to_string(request.body.size()) +
              " bytes; at most " +
              std::to_string(context.limits.max_body_bytes) + " are accepted");
        }
        DecodedPart part;
        std::string_view mesh_bytes;
        if (IsStlType(media)) {
          RejectQuery(request, {"name", "thickness_mm", "material"},
                      "is not a parameter of an STL upload (name, "
                      "thickness_mm, material)");
          if (request.body.empty()) {
            throw ApiError::BadRequest(
                "the request body is empty; send the STL file");
          }
          part = DecodeMeshPart(request.body, request.Query("name"),
                                request.Query("thickness_mm"),
                                request.Query("material"));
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
      });

  router.Add(
      "GET", "/api/v1/parts",
      {.summary = "List parts, newest first",
       .tag = "parts",
       .query = {{"limit", "integer", "page size, 1–1000 (default 50)"},
                 {"cursor", "string", "next_cursor of the previous page"}},
       .responses = {{200,
                      "A page of parts",
                      "application/json",
                      {{"type", "object"},
                       {"properties",
                        {{"items", {{"type", "array"}, {"items", kPartSchema}}},
                         {"next_cursor", {{"type", {"string", "null"}}}}}}}}}},
      [&context](Request& request) {
        // Unknown parameters: refused by the router (RouteDoc::query).
        int limit = static_cast<int>(
            QueryNumber(request, "limit",
                        {.min = 1, .max = 1000, .integer = true})
                .value_or(50));
        auto cursor = request.Query("cursor");
        if (cursor && !storage::DecodeCursor(*cursor)) {
          throw ApiError::Unprocessable("/query/cursor",
                                        "is not a cursor of this list");
        }
        storage::PartRepository parts(context.database());
        auto page = parts.List(limit, cursor);
        json items = json::array();
        for (const auto& part : page.items) items.push_back(PartJson(part));
        return Response::Json(
            200, {{"items", items},
                  {"next_cursor", page.next_cursor ? json(*page.next_cursor)
                                                   : json(nullptr)}});
      });

  router.Add(
      "GET", "/api/v1/parts/{id}",
      {.summary = "A part: shape, resolved material, defects and surfaces",
       .tag = "parts",
       .responses = {{200, "The part", "application/json", kPartSchema},
                     {404, "No part with this id",
                      "application/problem+json"}}},
      [&context](Request& request) {
        const std::string& id = request.path_params.at("id");
        storage::PartRepository parts(context.database());
        auto record = parts.Get(id, /*with_mesh=*/false);
        if (!record) throw ApiError::NotFound("no part with id '" + id + "'");
        return Response::Json(200, PartJson(*record));
      });

  router.Add(
      "DELETE", "/api/v1/parts/{id}",
      {.summary = "Delete a part (finished jobs keep their results)",
       .tag = "parts",
       .responses = {{204, "Deleted", ""},
                     {404, "No part with this id", "application/problem+json"},
                     {409, "A queued or running job uses the part",
                      "application/problem+json"}}},
      [&context](Request& request) {
        const std::string& id = request.path_params.at("id");
        storage::PartRepository parts(context.database());
        switch (parts.Delete(id)) {
          case storage::PartDeleteResult::kNotFound:
            throw ApiError::NotFound("no part with id '" + id + "'");
          case storage::PartDeleteResult::kInUse:
            throw ApiError::Conflict(
                "part '" + id +
                "' is used by a queued or running job; cancel the job or "
                "wait until it ends");
          case storage::PartDeleteResult::kDeleted:
            break;
        }
        context.database().IncrementalVacuum();
        Response r;
        r.status = 204;
        r.content_type = "application/json";
        return r;
      });
}

}  // namespace utcell::api
