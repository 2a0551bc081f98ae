#include "api/part_json.h"

#include <Eigen/Core>
#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "api/problem.h"
#include "api/weld_part_json.h"
#include "engine/core/errors.h"
#include "engine/core/format.h"
#include "storage/database.h"

namespace utcell::api {

namespace {

using nlohmann::json;

constexpr NumberRule kLength{.max = kMaxLengthMm, .exclusive_min = 0.0};
constexpr NumberRule kCoordinate{.min = -kMaxLengthMm, .max = kMaxLengthMm};
constexpr NumberRule kAngleDeg{.min = -360.0, .max = 360.0};
constexpr double kDegToRad = std::numbers::pi / 180.0;

std::string Join(const std::vector<std::string>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return out;
}

/// Printable ASCII only, at most 80 bytes: an STL header is arbitrary bytes.
std::string Printable(std::string_view s) {
  std::string out;
  for (char c : s) {
    if (out.size() >= 80) break;
    if (c >= 0x20 && c < 0x7f) out += c;
  }
  return out;
}

bool IsUtf8(const std::string& s) {
  try {
    (void)json(s).dump();
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

// Engine field names of a mesh part are not "shape."-prefixed (MeshSurface).
std::string EnginePointer(const std::string& field, bool mesh) {
  if (mesh && field == "stl") return "/shape/mesh";
  if (mesh && field == "thickness_mm") return "/shape/thickness_mm";
  return FieldToPointer("", field);
}

struct ShapeResult {
  std::optional<parts::Shape> shape;
  std::optional<welds::WeldShape> weld;
  json spec = json::object();
};

// Reads "/shape/<member>" into `spec` (when present and valid) and returns it.
std::optional<double> ShapeNumber(Validator& v, json& spec,
                                  const std::string& member, NumberRule rule,
                                  bool required = true) {
  auto value = v.Number("/shape/" + member, rule, required);
  if (value) spec[member] = *value;
  return value;
}

template <typename S>
void CheckAnalytic(Validator& v, ShapeResult& out, const S& s) {
  try {
    parts::ValidateShape(s);
    out.shape = s;
  } catch (const utcell::InvalidArgument& e) {
    v.Error(FieldToPointer("", e.field()), e.what());
  }
}

void CheckWeld(Validator& v, ShapeResult& out, const welds::WeldShape& w) {
  try {
    welds::ValidateWeld(w);
    out.weld = w;
  } catch (const utcell::InvalidArgument& e) {
    // "weld.gamma_rad" is the request's "/shape/gamma_deg".
    std::string field = e.field();
    if (field.starts_with("weld.")) field = "shape." + field.substr(5);
    if (field.ends_with("_rad"))
      field = field.substr(0, field.size() - 4) + "_deg";
    v.Error(FieldToPointer("", field), e.what());
  }
}

ShapeResult DecodeShape(
    Validator& v, const std::shared_ptr<const parts::TriangleMesh>& mesh) {
  ShapeResult out;
  if (!v.Object("/shape")) return out;
  auto type = v.String("/shape/type", true, 64);
  if (!type) return out;
  json& spec = out.spec;
  spec["type"] = *type;
  const std::string& t = *type;
  if (t == "plate") {
    v.RejectUnknown("/shape",
                    {"type", "length_mm", "width_mm", "thickness_mm"});
    auto l = ShapeNumber(v, spec, "length_mm", kLength);
    auto w = ShapeNumber(v, spec, "width_mm", kLength);
    auto th = ShapeNumber(v, spec, "thickness_mm", kLength);
    if (l && w && th) CheckAnalytic(v, out, parts::PlateShape{*l, *w, *th});
  } else if (t == "semi_enclosed_box") {
    v.RejectUnknown("/shape", {"type", "length_mm", "width_mm", "height_mm",
                               "thickness_mm"});
    auto l = ShapeNumber(v, spec, "length_mm", kLength);
    auto w = ShapeNumber(v, spec, "width_mm", kLength);
    auto h = ShapeNumber(v, spec, "height_mm", kLength);
    auto th = ShapeNumber(v, spec, "thickness_mm", kLength);
    if (l && w && h && th) {
      CheckAnalytic(v, out, parts::SemiEnclosedBoxShape{*l, *w, *h, *th});
    }
  } else if (t == "tube") {
    v.RejectUnknown("/shape", {"type", "outer_diameter_mm", "thickness_mm",
                               "length_mm", "open_ends"});
    auto od = ShapeNumber(v, spec, "outer_diameter_mm", kLength);
    auto th = ShapeNumber(v, spec, "thickness_mm", kLength);
    auto l = ShapeNumber(v, spec, "length_mm", kLength);
    bool ends_given = v.Find("/shape/open_ends", false) != nullptr;
    auto ends = v.Number("/shape/open_ends",
                         {.min = 1, .max = 2, .integer = true}, false);
    spec["open_ends"] = static_cast<int>(ends.value_or(2));
    if (od && th && l && (ends || !ends_given)) {
      CheckAnalytic(
          v, out,
          parts::TubeShape{*od, *th, *l, static_cast<int>(ends.value_or(2))});
    }
  } else if (t == "mesh") {
    if (!mesh) {
      v.Error("/shape/type",
              "mesh parts are created by uploading the STL file: POST "
              "/api/v1/parts?name=&thickness_mm=&material= with Content-Type "
              "model/stl");
      return out;
    }
    v.RejectUnknown(
        "/shape", {"type", "thickness_mm", "facets", "vertices", "solid_name"});
    auto th = ShapeNumber(v, spec, "thickness_mm", kLength);
    spec["facets"] = mesh->triangles.size();
    spec["vertices"] = mesh->vertices.size();
    spec["solid_name"] = Printable(mesh->solid_name);
    if (th) out.shape = parts::MeshShape{mesh, *th};
  } else if (t == "pipe_circumferential_weld") {
    v.RejectUnknown("/shape", {"type", "radius_mm", "z_mm"});
    auto r = ShapeNumber(v, spec, "radius_mm", kLength);
    auto z = ShapeNumber(v, spec, "z_mm", kCoordinate);
    if (r && z) CheckWeld(v, out, welds::CircumferentialWeld{*r, *z});
  } else if (t == "pipe_longitudinal_weld") {
    v.RejectUnknown("/shape", {"type", "radius_mm", "azimuth_deg", "z_start_mm",
                               "length_mm"});
    auto r = ShapeNumber(v, spec, "radius_mm", kLength);
    auto a = ShapeNumber(v, spec, "azimuth_deg", kAngleDeg);
    auto z = ShapeNumber(v, spec, "z_start_mm", kCoordinate);
    auto l = ShapeNumber(v, spec, "length_mm", kLength);
    if (r && a && z && l) {
      CheckWeld(v, out, welds::LongitudinalWeld{*r, *a * kDegToRad, *z, *l});
    }
  } else if (t == "elbow_weld") {
    v.RejectUnknown("/shape", {"type", "radius_mm", "bend_radius_mm", "z_mm",
                               "bend_azimuth_deg"});
    auto r = ShapeNumber(v, spec, "radius_mm", kLength);
    auto rb = ShapeNumber(v, spec, "bend_radius_mm", kLength);
    auto z = ShapeNumber(v, spec, "z_mm", kCoordinate);
    auto a = ShapeNumber(v, spec, "bend_azimuth_deg", kAngleDeg);
    if (r && rb && z && a) {
      CheckWeld(v, out, welds::ElbowWeld{*r, *rb, *z, *a * kDegToRad});
    }
  } else if (t == "branch_weld") {
    v.RejectUnknown("/shape",
                    {"type", "r1_mm", "r2_mm", "z0k_mm", "gamma_deg"});
    auto r1 = ShapeNumber(v, spec, "r1_mm", kLength);
    auto r2 = ShapeNumber(v, spec, "r2_mm", kLength);
    auto z = ShapeNumber(v, spec, "z0k_mm", kCoordinate);
    auto g = ShapeNumber(v, spec, "gamma_deg", kAngleDeg);
    if (r1 && r2 && z && g) {
      CheckWeld(v, out, welds::BranchWeld{*r1, *r2, *z, *g * kDegToRad});
    }
  } else {
    v.Error("/shape/type", "unknown shape type '" + t +
                               "'; known types: " + Join(PartShapeTypes()));
  }
  return out;
}

json DefectJson(const parts::Defect& d) {
  json out = {{"type", parts::DefectTypeName(d.type)},
              {"surface", d.surface},
              {"depth_mm", d.depth_mm}};
  if (d.type == parts::DefectType::kPolygon) {
    json vertices = json::array();
    for (const auto& p : d.vertices_mm) vertices.push_back({p.x(), p.y()});
    out["vertices_mm"] = std::move(vertices);
  } else {
    out["center_mm"] = {d.center_mm.x(), d.center_mm.y()};
    out["diameter_mm"] = d.diameter_mm;
  }
  if (d.type != parts::DefectType::kFlatBottomHole) {
    out["transmission"] = d.transmission;
  }
  return out;
}

// One defect's members; nullopt (with errors recorded) when any is invalid.
/// A defect as decoded, and where a mesh part's defect was given in W
/// instead of on the chart (position_W_mm: projected once the surface is
/// built).
struct DecodedDefect {
  parts::Defect defect;
  std::optional<Eigen::Vector3d> position_W;
};

std::optional<DecodedDefect> DecodeDefect(Validator& v, const std::string& p) {
  if (!v.Object(p)) return std::nullopt;
  auto type =
      v.Enum(p + "/type", {"disc", "polygon", "flat_bottom_hole"}, true);
  if (!type) return std::nullopt;
  parts::Defect d;
  parts::ParseDefectType(*type, d.type);
  bool ok = true;
  if (d.type == parts::DefectType::kDisc) {
    v.RejectUnknown(p, {"type", "surface", "center_mm", "position_W_mm",
                        "diameter_mm", "depth_mm", "transmission"});
  } else if (d.type == parts::DefectType::kPolygon) {
    v.RejectUnknown(
        p, {"type", "surface", "vertices_mm", "depth_mm", "transmission"});
  } else {
    v.RejectUnknown(p, {"type", "surface", "center_mm", "position_W_mm",
                        "diameter_mm", "depth_mm"});
  }
  std::optional<Eigen::Vector3d> position_W;
  auto surface = v.String(p + "/surface", true, 64);
  if (surface) {
    d.surface = *surface;
  } else {
    ok = false;
  }
  if (d.type == parts::DefectType::kPolygon) {
    const json* vertices =
        v.Array(p + "/vertices_mm", true, kMaxPolygonVertices);
    if (!vertices) {
      ok = false;
    } else if (vertices->size() < 3) {
      v.Error(p + "/vertices_mm", "a polygon needs at least 3 vertices, got " +
                                      std::to_string(vertices->size()));
      ok = false;
    } else {
      for (size_t j = 0; j < vertices->size(); ++j) {
        auto uv = v.Vector(p + "/vertices_mm/" + std::to_string(j), 2);
        if (uv) {
          d.vertices_mm.emplace_back((*uv)[0], (*uv)[1]);
        } else {
          ok = false;
        }
      }
    }
  } else if (v.Find(p + "/position_W_mm", false)) {
    // A point of W in the wall: its chart coordinates and depth follow
    // from the surface (DecodePart).
    if (v.Find(p + "/center_mm", false)) {
      v.Error(p + "/position_W_mm",
              "give center_mm or position_W_mm, not both");
      ok = false;
    }
    if (v.Find(p + "/depth_mm", false)) {
      v.Error(p + "/depth_mm",
              "is the depth of position_W_mm below the surface; leave it "
              "out");
      ok = false;
    }
    auto x = v.Vector(p + "/position_W_mm", 3);
    auto dia = v.Number(p + "/diameter_mm", kLength);
    if (x) position_W = Eigen::Vector3d((*x)[0], (*x)[1], (*x)[2]);
    if (dia) d.diameter_mm = *dia;
    ok = ok && x && dia;
  } else {
    auto c = v.Vector(p + "/center_mm", 2);
    auto dia = v.Number(p + "/diameter_mm", kLength);
    if (c) d.center_mm = {(*c)[0], (*c)[1]};
    if (dia) d.diameter_mm = *dia;
    ok = ok && c && dia;
  }
  const bool fbh = d.type == parts::DefectType::kFlatBottomHole;
  const bool depth_given =
      !position_W && v.Find(p + "/depth_mm", false) != nullptr;
  if (!position_W) {
    auto depth = fbh ? v.Number(p + "/depth_mm", kLength)
                     : v.Number(p + "/depth_mm",
                                {.min = 0.0, .max = kMaxLengthMm}, false);
    if (depth) {
      d.depth_mm = *depth;
    } else if (fbh || depth_given) {
      ok = false;
    }
  }
  if (!fbh) {
    const bool given = v.Find(p + "/transmission", false) != nullptr;
    auto tr = v.Number(p + "/transmission", {.min = 0.0, .max = 1.0}, false);
    if (tr) {
      d.transmission = *tr;
    } else if (given) {
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return DecodedDefect{d, position_W};
}

/// How far (mm) a defect's position_W_mm may lie off the surface's normal
/// through its foot, and outside the scanned side, and still count as in
/// the wall: rounding of a point read off a drawing or a CAD model.
constexpr double kPositionToleranceMm = 0.5;

/// A defect given by position_W_mm on a mesh surface: its chart
/// coordinates (the foot of the point on the surface) and depth (along the
/// inward normal there), or an error at `pointer`.
void PlaceDefect(Validator& v, const std::string& pointer,
                 const parts::Surface& surface, const Eigen::Vector3d& x_W,
                 parts::Defect& d) {
  const parts::SurfaceProjection foot = surface.Project(x_W);
  parts::SurfacePoint at;
  try {
    at = surface.Evaluate(foot.u_mm, foot.v_mm);
  } catch (const utcell::InvalidArgument&) {
    v.Error(pointer, "the point is not over the charted surface");
    return;
  }
  const Eigen::Vector3d off = x_W - at.p_W;
  const double along = off.dot(at.n_W);
  const double across = (off - along * at.n_W).norm();
  const double t = surface.wall_thickness_mm();
  if (across > kPositionToleranceMm) {
    v.Error(pointer, "the point is " + utcell::FormatNumber(across) +
                         " mm beside the surface's normal through its "
                         "nearest point: it is not over the charted patch "
                         "(at most " +
                         utcell::FormatNumber(kPositionToleranceMm) + " mm)");
    return;
  }
  if (along > kPositionToleranceMm || along < -t) {
    v.Error(pointer, "the point is " + utcell::FormatNumber(-along) +
                         " mm below the scanned surface; it must lie in "
                         "the wall, 0 to " +
                         utcell::FormatNumber(t) + " mm");
    return;
  }
  d.center_mm = {foot.u_mm, foot.v_mm};
  // A disc inside the wall at most; a flat-bottom hole at least a hair deep.
  const double deepest = std::nextafter(t, 0.0);
  d.depth_mm = std::clamp(-along, 0.0, deepest);
  if (d.type == parts::DefectType::kFlatBottomHole && d.depth_mm <= 0.0)
    v.Error(pointer, "a flat-bottom hole's point must lie below the surface");
}

}  // namespace

const std::vector<std::string>& PartShapeTypes() {
  static const std::vector<std::string> kTypes = {"plate",
                                                  "semi_enclosed_box",
                                                  "tube",
                                                  "pipe_circumferential_weld",
                                                  "pipe_longitudinal_weld",
                                                  "elbow_weld",
                                                  "branch_weld"};
  return kTypes;
}

bool IsWeldShapeType(std::string_view type) {
  return type == "pipe_circumferential_weld" ||
         type == "pipe_longitudinal_weld" || type == "elbow_weld" ||
         type == "branch_weld";
}

std::optional<ultrasound::Material> DecodeMaterial(Validator& v,
                                                   std::string_view pointer) {
  const std::string p(pointer);
  const json* node = v.Find(p, true);
  if (!node) return std::nullopt;
  if (node->is_string()) {
    const auto& name = node->get_ref<const std::string&>();
    if (const ultrasound::Material* m = ultrasound::FindMaterial(name)) {
      return *m;
    }
    v.Error(p, "unknown material '" + name.substr(0, 64) +
                   "'; the library has: " + Join(ultrasound::MaterialNames()) +
                   " (or give an object with name, velocity_m_per_s, "
                   "density_kg_per_m3, attenuation_db_per_mm, "
                   "attenuation_ref_mhz)");
    return std::nullopt;
  }
  if (!node->is_object()) {
    v.Error(p, "must be a material name or an object, got " +
                   std::string(JsonTypeName(*node)));
    return std::nullopt;
  }
  v.RejectUnknown(p, {"name", "velocity_m_per_s", "density_kg_per_m3",
                      "attenuation_db_per_mm", "attenuation_ref_mhz",
                      "attenuation_exponent"});
  // The physical ranges of ValidateMaterial, checked here so that every bad
  // member is reported at once.
  auto name = v.String(p + "/name", true, 64);
  auto c = v.Number(p + "/velocity_m_per_s", {.min = 100, .max = 12000});
  auto rho = v.Number(p + "/density_kg_per_m3", {.min = 1, .max = 25000});
  auto att = v.Number(p + "/attenuation_db_per_mm", {.min = 0, .max = 10});
  auto ref = v.Number(p + "/attenuation_ref_mhz", {.min = 0.1, .max = 100});
  const bool n_given = v.Find(p + "/attenuation_exponent", false) != nullptr;
  auto n = v.Number(p + "/attenuation_exponent", {.min = 0, .max = 3}, false);
  if (name && name->empty()) {
    v.Error(p + "/name", "must not be empty");
    return std::nullopt;
  }
  if (!name || !c || !rho || !att || !ref || (n_given && !n)) {
    return std::nullopt;
  }
  ultrasound::Material m;
  m.name = *name;
  m.velocity_m_per_s = *c;
  m.density_kg_per_m3 = *rho;
  m.attenuation_db_per_mm = *att;
  m.attenuation_ref_mhz = *ref;
  m.attenuation_exponent = n.value_or(1.0);
  try {
    ultrasound::ValidateMaterial(m);
  } catch (const utcell::InvalidArgument& e) {
    v.Error(p + "/" + e.field(), e.what());
    return std::nullopt;
  }
  return m;
}

json MaterialJson(const ultrasound::Material& m) {
  return {{"name", m.name},
          {"velocity_m_per_s", m.velocity_m_per_s},
          {"density_kg_per_m3", m.density_kg_per_m3},
          {"attenuation_db_per_mm", m.attenuation_db_per_mm},
          {"attenuation_ref_mhz", m.attenuation_ref_mhz},
          {"attenuation_exponent", m.attenuation_exponent}};
}

json SurfacesJson(const parts::Part& part) {
  json out = json::array();
  for (const auto& s : part.surfaces()) {
    const parts::UvBounds b = s->bounds();
    out.push_back({{"name", s->name()},
                   {"u_mm", {b.u_min_mm, b.u_max_mm}},
                   {"v_mm", {b.v_min_mm, b.v_max_mm}},
                   {"v_periodic", b.v_periodic},
                   {"wall_thickness_mm", s->wall_thickness_mm()}});
  }
  return out;
}

namespace {

// Checks each defect against its surface so that all defect errors are
// reported together (a mesh's surface is built for it: its chart); a defect
// given by position_W_mm is placed on the surface here.
void CheckDefects(
    Validator& v, const ShapeResult& shape,
    std::vector<std::optional<parts::Defect>>& defects,
    const std::vector<std::optional<Eigen::Vector3d>>& positions_W) {
  const auto* mesh_shape = std::get_if<parts::MeshShape>(&*shape.shape);
  const bool is_mesh = mesh_shape != nullptr;
  std::vector<std::shared_ptr<const parts::Surface>> surfaces;
  if (mesh_shape) {
    try {
      surfaces.push_back(std::make_shared<const parts::MeshSurface>(
          *mesh_shape->mesh, mesh_shape->thickness_mm));
    } catch (const utcell::InvalidArgument& e) {
      throw ApiError::Unprocessable(EnginePointer(e.field(), true), e.what());
    }
  } else {
    surfaces = std::visit(
        [](const auto& s)
            -> std::vector<std::shared_ptr<const parts::Surface>> {
          using T = std::decay_t<decltype(s)>;
          if constexpr (std::is_same_v<T, parts::MeshShape>) {
            return {};
          } else {
            return parts::MakeSurfaces(s);
          }
        },
        *shape.shape);
  }
  std::vector<std::string> names;
  for (const auto& s : surfaces) names.push_back(s->name());
  for (size_t i = 0; i < defects.size(); ++i) {
    if (!defects[i]) continue;
    const parts::Surface* surface = nullptr;
    for (const auto& s : surfaces) {
      if (s->name() == defects[i]->surface) surface = s.get();
    }
    const std::string index = std::to_string(i);
    if (!surface) {
      v.Error("/defects/" + index + "/surface",
              "unknown surface '" + defects[i]->surface + "' of a " +
                  shape.spec.value("type", "") +
                  "; its surfaces are: " + Join(names));
      continue;
    }
    if (positions_W[i]) {
      if (!is_mesh) {
        v.Error("/defects/" + index + "/position_W_mm",
                "is for mesh parts; give center_mm on the surface's "
                "(u, v)");
        continue;
      }
      const std::size_t before = v.errors().size();
      PlaceDefect(v, "/defects/" + index + "/position_W_mm", *surface,
                  *positions_W[i], *defects[i]);
      if (v.errors().size() != before) continue;
    }
    try {
      parts::ValidateDefect(*defects[i], *surface, "defects[" + index + "]");
      if (is_mesh && defects[i]->type != parts::DefectType::kPolygon) {
        // The chart's bounds rectangle may hold holes: the centre must be
        // on a charted facet.
        surface->Evaluate(defects[i]->center_mm.x(), defects[i]->center_mm.y());
      }
    } catch (const utcell::InvalidArgument& e) {
      const std::string field = e.field() == "u_mm" || e.field() == "v_mm"
                                    ? "defects[" + index + "].center_mm"
                                    : e.field();
      v.Error(FieldToPointer("", field), e.what());
    }
  }
}

bool GivesWeldWall(const json& body) {
  if (body.contains("wall_mm") || body.contains("bead") ||
      body.contains("haz_mm")) {
    return true;
  }
  // A stored geometry's spec has "defects": [] (weld shapes carried none).
  auto it = body.find("defects");
  return it != body.end() && !(it->is_array() && it->empty());
}

// A weld shape's part: a geometry (material as the other parts', no defects),
// or with its wall (wall_mm, a wall material, bead, haz_mm, defects in weld
// coordinates) checked as the pulse_echo_weld job checks them.
DecodedPart DecodeWeldPart(Validator& v, const json& body,
                           const std::optional<std::string>& name,
                           const ShapeResult& shape) {
  DecodedPart out;
  out.shape_type = shape.spec.value("type", "");
  out.spec = {{"name", name.value_or("")},
              {"shape", shape.spec},
              {"defects", json::array()},
              {"surfaces", json::array()}};
  if (!GivesWeldWall(body)) {
    auto material = DecodeMaterial(v, "/material");
    v.ThrowIfErrors();
    out.name = *name;
    out.spec["material"] = MaterialJson(*material);
    out.weld = *shape.weld;
    return out;
  }
  welds::WeldPart part;
  if (!body.contains("wall_mm")) {
    v.Error("/wall_mm",
            "is required with bead, haz_mm or defects: the thickness of the "
            "wall the probe rides on (a branch weld's: the main pipe's)");
  }
  auto wall = v.Number("/wall_mm", kLength, false);
  auto material = DecodeWallMaterial(v, "/material", true);
  DecodeWeldBead(v, "/bead", /*with_haz=*/false, &part.bead);
  if (auto haz = v.Number("/haz_mm", {}, false)) part.bead.haz_width_mm = *haz;
  DecodeWeldDefects(v, "/defects", &part.defects);
  if (v.ok() && shape.weld) {
    part.shape = *shape.weld;
    part.wall_mm = *wall;
    part.material = *material;
    try {
      ValidateWeldPart(part);
    } catch (const utcell::InvalidArgument& e) {
      v.Error(WeldPartFieldPointer(e.field()), e.what());
    }
  }
  v.ThrowIfErrors();
  out.name = *name;
  out.spec["material"] = WallMaterialJson(part.material);
  out.spec["wall_mm"] = part.wall_mm;
  out.spec["bead"] = WeldBeadJson(part.bead, /*with_haz=*/false);
  out.spec["haz_mm"] = part.bead.haz_width_mm;
  out.spec["defects"] = WeldDefectsJson(part.defects);
  out.weld = *shape.weld;
  out.weld_part = std::move(part);
  return out;
}

}  // namespace

DecodedPart DecodePart(const json& body,
                       std::shared_ptr<const parts::TriangleMesh> mesh) {
  if (!body.is_object()) {
    throw ApiError::Unprocessable("", "a part must be a JSON object, got " +
                                          std::string(JsonTypeName(body)));
  }
  Validator v(body);
  const bool weld = body.contains("shape") && body["shape"].is_object() &&
                    body["shape"].contains("type") &&
                    body["shape"]["type"].is_string() &&
                    IsWeldShapeType(body["shape"]["type"].get<std::string>());
  if (weld) {
    v.RejectUnknown("", {"name", "shape", "material", "defects", "wall_mm",
                         "bead", "haz_mm"});
  } else {
    v.RejectUnknown("", {"name", "shape", "material", "defects"});
  }
  auto name = v.String("/name", true, kMaxPartNameBytes);
  if (name && name->empty()) v.Error("/name", "must not be empty");
  ShapeResult shape = DecodeShape(v, mesh);
  if (weld) return DecodeWeldPart(v, body, name, shape);
  auto material = DecodeMaterial(v, "/material");

  const json* defects_node = v.Array("/defects", false, kMaxDefects);
  std::vector<std::optional<parts::Defect>> defects;
  std::vector<std::optional<Eigen::Vector3d>> positions_W;
  if (defects_node) {
    for (size_t i = 0; i < defects_node->size(); ++i) {
      auto decoded = DecodeDefect(v, "/defects/" + std::to_string(i));
      defects.push_back(decoded ? std::optional(decoded->defect)
                                : std::nullopt);
      positions_W.push_back(decoded ? decoded->position_W : std::nullopt);
    }
  }
  const auto* mesh_shape =
      shape.shape ? std::get_if<parts::MeshShape>(&*shape.shape) : nullptr;
  const bool is_mesh = mesh_shape != nullptr;
  if (shape.shape && !defects.empty()) {
    CheckDefects(v, shape, defects, positions_W);
  }
  v.ThrowIfErrors();

  DecodedPart out;
  out.name = *name;
  out.shape_type = shape.spec.value("type", "");
  json defects_json = json::array();
  std::vector<parts::Defect> list;
  for (const auto& d : defects) {
    defects_json.push_back(DefectJson(*d));
    list.push_back(*d);
  }
  out.spec = {{"name", *name},
              {"shape", shape.spec},
              {"material", MaterialJson(*material)},
              {"defects", defects_json},
              {"surfaces", json::array()}};
  try {
    auto part = std::make_shared<const parts::Part>(
        parts::MakePart(*name, *shape.shape, *material, std::move(list)));
    out.spec["surfaces"] = SurfacesJson(*part);
    out.part = std::move(part);
  } catch (const utcell::InvalidArgument& e) {
    throw ApiError::Unprocessable(EnginePointer(e.field(), is_mesh), e.what());
  }
  return out;
}

DecodedPart DecodeMeshPart(std::string_view stl,
                           const std::optional<std::string>& name,
                           const std::optional<std::string>& thickness_mm,
                           const std::optional<std::string>& material,
                           const std::optional<std::string>& defects) {
  std::vector<FieldError> errors;
  json defects_json;
  if (defects) {
    defects_json = json::parse(*defects, nullptr, /*allow_exceptions=*/false);
    if (defects_json.is_discarded() || !defects_json.is_array()) {
      errors.push_back({"/query/defects",
                        "must be a JSON array of defects (as a JSON part's "
                        "\"defects\"), URL-encoded"});
    }
  }
  if (!name || name->empty()) {
    errors.push_back({"/query/name", "is required: the part's name"});
  } else if (name->size() > kMaxPartNameBytes || !IsUtf8(*name)) {
    errors.push_back({"/query/name", "must be UTF-8 text of at most " +
                                         std::to_string(kMaxPartNameBytes) +
                                         " bytes"});
  }
  double thickness = 0.0;
  if (!thickness_mm) {
    errors.push_back(
        {"/query/thickness_mm", "is required: the wall thickness in mm"});
  } else {
    char* end = nullptr;
    errno = 0;
    thickness = std::strtod(thickness_mm->c_str(), &end);
    if (thickness_mm->empty() || *end != '\0' || errno == ERANGE ||
        !std::isfinite(thickness) || thickness <= 0.0 ||
        thickness > kMaxLengthMm) {
      errors.push_back({"/query/thickness_mm",
                        "must be a finite length in (0, " +
                            std::to_string(static_cast<int>(kMaxLengthMm)) +
                            "] mm, got '" + thickness_mm->substr(0, 32) + "'"});
    }
  }
  const ultrasound::Material* m = nullptr;
  if (!material) {
    errors.push_back(
        {"/query/material",
         "is required: one of " + Join(ultrasound::MaterialNames())});
  } else if (!(m = ultrasound::FindMaterial(*material))) {
    errors.push_back(
        {"/query/material",
         "unknown material '" + material->substr(0, 64) +
             "'; the library has: " + Join(ultrasound::MaterialNames())});
  }
  std::shared_ptr<const parts::TriangleMesh> mesh;
  try {
    mesh = std::make_shared<const parts::TriangleMesh>(
        parts::ParseStl(stl, parts::StlLimits{kMaxStlFacets}));
  } catch (const utcell::InvalidArgument& e) {
    errors.push_back({"/body", e.what()});
  }
  if (!errors.empty()) throw ApiError::Unprocessable(std::move(errors));

  json body = {{"name", *name},
               {"shape", {{"type", "mesh"}, {"thickness_mm", thickness}}},
               {"material", MaterialJson(*m)}};
  if (defects) body["defects"] = std::move(defects_json);
  try {
    return DecodePart(body, mesh);
  } catch (const ApiError& e) {
    // Report in the terms of the upload: query parameters and the body.
    std::vector<FieldError> mapped;
    for (FieldError f : e.errors()) {
      if (f.pointer == "/shape/thickness_mm") {
        f.pointer = "/query/thickness_mm";
      } else if (f.pointer == "/shape/mesh" ||
                 f.pointer.starts_with("/shape")) {
        f.pointer = "/body";
      } else if (f.pointer == "/name") {
        f.pointer = "/query/name";
      } else if (f.pointer.starts_with("/material")) {
        f.pointer = "/query/material";
      } else if (f.pointer.starts_with("/defects")) {
        f.pointer = "/query" + f.pointer;
      }
      mapped.push_back(std::move(f));
    }
    if (mapped.empty()) throw;
    throw ApiError::Unprocessable(std::move(mapped));
  }
}

json PartJson(const storage::PartRecord& record) {
  json out;
  try {
    out = json::parse(record.spec_json);
  } catch (const json::exception& e) {
    // Our own data: a corrupt row is a server fault, not the client's (500).
    throw std::runtime_error("part '" + record.id +
                             "' has a corrupt spec_json: " + e.what());
  }
  out["id"] = record.id;
  out["created_at"] = record.created_at;
  if (record.has_mesh) out["mesh_bytes"] = record.mesh_bytes;
  return out;
}

storage::NewPart ToNewPart(const DecodedPart& part,
                           std::string_view mesh_bytes) {
  storage::NewPart out;
  out.name = part.name;
  out.shape_type = part.shape_type;
  out.spec_json =
      part.spec.dump(-1, ' ', false, json::error_handler_t::replace);
  if (!mesh_bytes.empty()) {
    const auto* begin = reinterpret_cast<const std::byte*>(mesh_bytes.data());
    out.mesh.emplace(begin, begin + mesh_bytes.size());
  }
  return out;
}

DecodedPart PartFromRecord(const storage::PartRecord& record,
                           std::string_view pointer) {
  const std::string p(pointer);
  auto fail = [&](const std::string& why) {
    return ApiError::Unprocessable(p, "the stored part '" + record.id +
                                          "' can no longer be built (" + why +
                                          "); create it again");
  };
  json spec;
  try {
    spec = json::parse(record.spec_json);
  } catch (const json::exception& e) {
    throw fail(std::string("its spec is not JSON: ") + e.what());
  }
  if (spec.is_object()) spec.erase("surfaces");
  std::shared_ptr<const parts::TriangleMesh> mesh;
  if (record.shape_type == "mesh") {
    if (!record.mesh) throw fail("its mesh was not read");
    const std::string_view bytes(
        reinterpret_cast<const char*>(record.mesh->data()),
        record.mesh->size());
    try {
      mesh = std::make_shared<const parts::TriangleMesh>(
          parts::ParseStl(bytes, parts::StlLimits{kMaxStlFacets}));
    } catch (const utcell::InvalidArgument& e) {
      throw fail(std::string("its mesh: ") + e.what());
    }
  }
  try {
    return DecodePart(spec, std::move(mesh));
  } catch (const ApiError& e) {
    throw fail(e.detail());
  }
}

std::shared_ptr<const parts::Part> LoadPart(storage::Database& db,
                                            const std::string& id,
                                            std::string_view pointer) {
  storage::PartRepository repo(db);
  auto record = repo.Get(id, /*with_mesh=*/true);
  if (!record) throw ApiError::NotFound("no part with id '" + id + "'");
  if (IsWeldShapeType(record->shape_type)) {
    throw ApiError::Unprocessable(
        std::string(pointer),
        "part '" + id + "' is a " + record->shape_type +
            " geometry without scannable surfaces; plan it with POST "
            "/api/v1/welds/plan or inspect it with a pulse_echo_weld job");
  }
  return PartFromRecord(*record, pointer).part;
}

welds::WeldShape LoadWeld(storage::Database& db, const std::string& id,
                          std::string_view pointer) {
  storage::PartRepository repo(db);
  auto record = repo.Get(id, /*with_mesh=*/false);
  if (!record) throw ApiError::NotFound("no part with id '" + id + "'");
  if (!IsWeldShapeType(record->shape_type)) {
    throw ApiError::Unprocessable(
        std::string(pointer), "part '" + id + "' is a " + record->shape_type +
                                  ", not a weld geometry (" +
                                  "pipe_circumferential_weld, "
                                  "pipe_longitudinal_weld, elbow_weld, "
                                  "branch_weld)");
  }
  return *PartFromRecord(*record, pointer).weld;
}

}  // namespace utcell::api
