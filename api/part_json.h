#pragma once

// JSON ↔ parts domain (shared/API.md "Parts"): decodes a part request into an
// engine parts::Part with every problem reported as a JSON pointer, encodes the
// part resource, and rebuilds a Part from its stored record (jobs and runners
// load parts by id through LoadPart).

#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/validate.h"
#include "engine/parts/mesh.h"
#include "engine/parts/part.h"
#include "engine/welds/weld_part.h"
#include "engine/welds/weld_shapes.h"
#include "storage/part_repository.h"

namespace utcell::storage {
class Database;
}

namespace utcell::api {

/// Request limits of a part: they keep one request's validation cheap
/// (polygon checks are quadratic in the vertex count).
inline constexpr size_t kMaxDefects = 1000;
inline constexpr size_t kMaxPolygonVertices = 256;
inline constexpr size_t kMaxPartNameBytes = 200;
/// Largest accepted length, mm (100 m): anything larger is a unit mistake.
inline constexpr double kMaxLengthMm = 1e5;
/// Facet limit of an STL upload (ParseStl's StlLimits).
inline constexpr size_t kMaxStlFacets = 2'000'000;

/// The shape types a JSON part request may name, and the weld geometries among
/// them; "mesh" parts come from STL uploads only.
const std::vector<std::string>& PartShapeTypes();
bool IsWeldShapeType(std::string_view type);

/// A decoded part: the normalised spec as stored (the part resource without
/// id and created_at) and what it builds.
struct DecodedPart {
  std::string name;
  std::string shape_type;  ///< "plate", ..., "mesh", or a weld type
  /// {"name", "shape", "material", "defects", "surfaces"}: numbers as given,
  /// defaults filled in, the material resolved to its full object.
  nlohmann::json spec;
  /// Set for plate, box, tube and mesh parts; null for weld geometries.
  std::shared_ptr<const parts::Part> part;
  /// Set for weld geometries (angles converted to radians).
  std::optional<welds::WeldShape> weld;
  /// Set for a weld part given with its wall (wall_mm, material, bead,
  /// haz_mm, defects in weld coordinates): what a pulse_echo_weld job
  /// inspects. Unset for a geometry only (planning).
  std::optional<welds::WeldPart> weld_part;
};

/// Decodes a part request {"name", "shape", "material", "defects"} (or a
/// stored spec, which may also carry "surfaces"). A weld shape may also take
/// the wall it is inspected on: "wall_mm", "bead" (cap_width_mm,
/// root_width_mm, bevel_angle_deg, reinforcement_mm), "haz_mm", "defects" in
/// weld coordinates (api/weld_part_json.h) and then a wall "material" (steel,
/// stainless_steel or an object with both velocities), checked as the
/// pulse_echo_weld job checks them (a defect outside the wall at
/// "/defects/2/d_mm"); without them it is a geometry (material as for the
/// other parts, no defects). Pointers are relative to the
/// body root ("/shape/length_mm", "/defects/2/center_mm"). `mesh` is the
/// parsed STL of a mesh part: shape type "mesh" is accepted only with it.
/// Throws ApiError 422 listing every problem found (missing members, wrong
/// types, unknown members, dimensions ≤ 0 or above kMaxLengthMm, walls that do
/// not fit, unknown materials or surfaces with the known names, defects
/// outside their surface or wall, self-intersecting polygons, limits).
DecodedPart DecodePart(const nlohmann::json& body,
                       std::shared_ptr<const parts::TriangleMesh> mesh = {});

/// Decodes the body of an STL upload with its query parameters `name`,
/// `thickness_mm`, `material` (a library name) and, optionally, `defects`
/// (a JSON array of defects on surface "mesh", each on the chart by
/// center_mm or as a point in the wall by position_W_mm) into a mesh part.
/// Errors: 422 naming "/query/<param>" (all of them at once; a defect's
/// member as "/query/defects/<i>/<member>") or "/body" (STL syntax,
/// facet count that disagrees with the size, > kMaxStlFacets facets, nothing
/// to chart).
DecodedPart DecodeMeshPart(
    std::string_view stl, const std::optional<std::string>& name,
    const std::optional<std::string>& thickness_mm,
    const std::optional<std::string>& material,
    const std::optional<std::string>& defects = std::nullopt);

/// The material member of a request: a library name or an object. Records
/// errors under `pointer`; nullopt when invalid. The result is the resolved
/// material with every number.
std::optional<ultrasound::Material> DecodeMaterial(Validator& v,
                                                   std::string_view pointer);

/// {"name", "velocity_m_per_s", "density_kg_per_m3", "attenuation_db_per_mm",
/// "attenuation_ref_mhz", "attenuation_exponent"}.
nlohmann::json MaterialJson(const ultrasound::Material& m);

/// [{"name", "u_mm": [min, max], "v_mm": [min, max], "v_periodic",
/// "wall_thickness_mm"}] of the part's surfaces, in the part's order.
nlohmann::json SurfacesJson(const parts::Part& part);

/// The part resource: the stored spec plus "id" and "created_at".
nlohmann::json PartJson(const storage::PartRecord& record);

/// The record to insert for a decoded part (mesh bytes given for mesh parts).
storage::NewPart ToNewPart(const DecodedPart& part,
                           std::string_view mesh_bytes = {});

/// Rebuilds the part of a stored record (spec_json, and the mesh blob for a
/// mesh part, which must have been read: Get(id, true)). Throws ApiError 422
/// at `pointer` when the stored spec no longer builds (e.g. a rule changed).
DecodedPart PartFromRecord(const storage::PartRecord& record,
                           std::string_view pointer = "/part_id");

/// Loads a scannable part by id for job validation and runners. Throws
/// ApiError 404 when no part has this id, and 422 at `pointer` when the part is
/// a weld geometry (no scannable surfaces) or no longer builds.
std::shared_ptr<const parts::Part> LoadPart(
    storage::Database& db, const std::string& id,
    std::string_view pointer = "/part_id");

/// Loads a weld geometry part by id. Throws ApiError 404 when unknown and 422
/// at `pointer` when the part is not a weld geometry.
welds::WeldShape LoadWeld(storage::Database& db, const std::string& id,
                          std::string_view pointer = "/part_id");

}  // namespace utcell::api
