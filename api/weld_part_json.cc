#include "api/weld_part_json.h"

#include <cstdint>
#include <type_traits>
#include <utility>
#include <variant>

#include "api/problem.h"
#include "engine/core/errors.h"

namespace utcell::api {
namespace {

using nlohmann::json;

std::string Names() {
  std::string out;
  for (const auto& n : welds::WallMaterialNames()) {
    out += (out.empty() ? "" : ", ") + n;
  }
  return out;
}

welds::DefectKind ReadDefectKind(Validator& v, const std::string& at,
                                 const std::string& type) {
  auto num = [&](const char* m, NumberRule rule, double fallback) {
    return v.Number(at + "/" + m, rule, false).value_or(fallback);
  };
  if (type == "side_drilled_hole") {
    v.RejectUnknown(
        at, {"id", "type", "s_mm", "y_mm", "d_mm", "diameter_mm", "length_mm"});
    return welds::SideDrilledHole{num("diameter_mm", {}, 2.4),
                                  num("length_mm", {}, 10.0)};
  }
  if (type == "flat_bottom_hole") {
    v.RejectUnknown(
        at, {"id", "type", "s_mm", "y_mm", "d_mm", "diameter_mm", "tilt_deg"});
    return welds::FlatBottomHole{num("diameter_mm", {}, 3.0),
                                 num("tilt_deg", {}, 60.0)};
  }
  if (type == "notch") {
    v.RejectUnknown(at, {"id", "type", "s_mm", "y_mm", "position", "height_mm",
                         "length_mm"});
    const std::string position =
        v.Enum(at + "/position", {"root", "cap"}, false).value_or("root");
    return welds::Notch{position == "root", num("height_mm", {}, 1.0),
                        num("length_mm", {}, 10.0)};
  }
  if (type == "lack_of_fusion") {
    v.RejectUnknown(
        at, {"id", "type", "s_mm", "d_mm", "side", "height_mm", "length_mm"});
    return welds::LackOfFusion{
        static_cast<int>(num("side", {.integer = true}, 1.0)),
        num("height_mm", {}, 2.0), num("length_mm", {}, 10.0)};
  }
  v.RejectUnknown(at, {"id", "type", "s_mm", "y_mm", "d_mm", "count",
                       "pore_diameter_mm", "cluster_radius_mm", "seed"});
  return welds::Porosity{
      static_cast<int>(num("count", {.integer = true}, 8.0)),
      num("pore_diameter_mm", {}, 0.6), num("cluster_radius_mm", {}, 2.0),
      static_cast<std::uint64_t>(
          num("seed", {.min = 0, .max = 4294967295.0, .integer = true}, 1.0))};
}

}  // namespace

std::optional<welds::WallMaterial> DecodeWallMaterial(Validator& v,
                                                      const std::string& p,
                                                      bool required) {
  const json* node = v.Find(p, required);
  if (!node) return std::nullopt;
  if (node->is_string()) {
    const auto& name = node->get_ref<const std::string&>();
    if (const welds::WallMaterial* m = welds::FindWallMaterial(name)) {
      return *m;
    }
    v.Error(p, "unknown wall material '" + name.substr(0, 64) +
                   "'; known: " + Names() +
                   " (or an object with name, longitudinal_m_per_s, "
                   "shear_m_per_s, density_kg_per_m3, longitudinal_db_per_mm, "
                   "shear_db_per_mm)");
    return std::nullopt;
  }
  if (!node->is_object()) {
    v.Error(p, "must be a wall material name (" + Names() +
                   ") or an object, got " + std::string(JsonTypeName(*node)));
    return std::nullopt;
  }
  v.RejectUnknown(
      p, {"name", "longitudinal_m_per_s", "shear_m_per_s", "density_kg_per_m3",
          "longitudinal_db_per_mm", "shear_db_per_mm", "attenuation_ref_mhz",
          "attenuation_exponent"});
  const std::size_t before = v.errors().size();
  welds::WallMaterial m;
  m.name = v.String(p + "/name", true, 64).value_or("");
  if (m.name.empty() && v.errors().size() == before) {
    v.Error(p + "/name", "must not be empty");
  }
  auto read = [&](const char* member, double* out, bool needed) {
    if (auto x = v.Number(p + "/" + member, {}, needed)) *out = *x;
  };
  read("longitudinal_m_per_s", &m.longitudinal_m_per_s, true);
  read("shear_m_per_s", &m.shear_m_per_s, true);
  read("density_kg_per_m3", &m.density_kg_per_m3, true);
  read("longitudinal_db_per_mm", &m.longitudinal_db_per_mm, true);
  read("shear_db_per_mm", &m.shear_db_per_mm, true);
  read("attenuation_ref_mhz", &m.attenuation_ref_mhz, false);
  read("attenuation_exponent", &m.attenuation_exponent, false);
  if (v.errors().size() != before) return std::nullopt;
  try {
    welds::ValidateWallMaterial(m, "material");
  } catch (const utcell::InvalidArgument& e) {
    const std::string field = e.field();  // "material.<member>"
    v.Error(p + "/" + field.substr(field.find('.') + 1), e.what());
    return std::nullopt;
  }
  return m;
}

json WallMaterialJson(const welds::WallMaterial& m) {
  return {{"name", m.name},
          {"longitudinal_m_per_s", m.longitudinal_m_per_s},
          {"shear_m_per_s", m.shear_m_per_s},
          {"density_kg_per_m3", m.density_kg_per_m3},
          {"longitudinal_db_per_mm", m.longitudinal_db_per_mm},
          {"shear_db_per_mm", m.shear_db_per_mm},
          {"attenuation_ref_mhz", m.attenuation_ref_mhz},
          {"attenuation_exponent", m.attenuation_exponent}};
}

void DecodeWeldBead(Validator& v, const std::string& p, bool with_haz,
                    welds::WeldBead* b) {
  if (!v.Object(p, false)) return;
  if (with_haz) {
    v.RejectUnknown(p, {"cap_width_mm", "root_width_mm", "bevel_angle_deg",
                        "reinforcement_mm", "haz_width_mm"});
  } else {
    if (v.Find(p + "/haz_width_mm", false)) {
      v.Error(p + "/haz_width_mm",
              "a weld part gives its heat-affected zone as haz_mm (beside "
              "bead)");
    }
    v.RejectUnknown(p, {"cap_width_mm", "root_width_mm", "bevel_angle_deg",
                        "reinforcement_mm", "haz_width_mm"});
  }
  auto read = [&](const char* m, double* out) {
    if (auto x = v.Number(p + "/" + m, {}, false)) *out = *x;
  };
  read("cap_width_mm", &b->cap_width_mm);
  read("root_width_mm", &b->root_width_mm);
  read("bevel_angle_deg", &b->bevel_angle_deg);
  read("reinforcement_mm", &b->reinforcement_mm);
  if (with_haz) read("haz_width_mm", &b->haz_width_mm);
}

json WeldBeadJson(const welds::WeldBead& b, bool with_haz) {
  json out = {{"cap_width_mm", b.cap_width_mm},
              {"root_width_mm", b.root_width_mm},
              {"bevel_angle_deg", b.bevel_angle_deg},
              {"reinforcement_mm", b.reinforcement_mm}};
  if (with_haz) out["haz_width_mm"] = b.haz_width_mm;
  return out;
}

void DecodeWeldDefects(Validator& v, const std::string& pointer,
                       std::vector<welds::WeldDefect>* out) {
  const json* defects = v.Array(pointer, false, kMaxWeldDefects);
  if (!defects) return;
  for (std::size_t i = 0; i < defects->size(); ++i) {
    const std::string at = pointer + "/" + std::to_string(i);
    if (!v.Object(at)) continue;
    welds::WeldDefect d;
    d.id = v.String(at + "/id").value_or("");
    const auto type =
        v.Enum(at + "/type", {"side_drilled_hole", "flat_bottom_hole", "notch",
                              "lack_of_fusion", "porosity"});
    d.s_mm = v.Number(at + "/s_mm").value_or(0.0);
    d.y_mm = v.Number(at + "/y_mm", {}, false).value_or(0.0);
    d.d_mm = v.Number(at + "/d_mm", {}, false).value_or(0.0);
    if (type) d.kind = ReadDefectKind(v, at, *type);
    out->push_back(d);
  }
}

json WeldDefectsJson(const std::vector<welds::WeldDefect>& defects) {
  json out = json::array();
  for (const welds::WeldDefect& d : defects) {
    json j = {{"id", d.id}, {"s_mm", d.s_mm}};
    std::visit(
        [&](const auto& k) {
          using T = std::decay_t<decltype(k)>;
          if constexpr (std::is_same_v<T, welds::SideDrilledHole>) {
            j["type"] = "side_drilled_hole";
            j["y_mm"] = d.y_mm;
            j["d_mm"] = d.d_mm;
            j["diameter_mm"] = k.diameter_mm;
            j["length_mm"] = k.length_mm;
          } else if constexpr (std::is_same_v<T, welds::FlatBottomHole>) {
            j["type"] = "flat_bottom_hole";
            j["y_mm"] = d.y_mm;
            j["d_mm"] = d.d_mm;
            j["diameter_mm"] = k.diameter_mm;
            j["tilt_deg"] = k.tilt_deg;
          } else if constexpr (std::is_same_v<T, welds::Notch>) {
            // The depth follows from the position and the height.
            j["type"] = "notch";
            j["y_mm"] = d.y_mm;
            j["position"] = k.root ? "root" : "cap";
            j["height_mm"] = k.height_mm;
            j["length_mm"] = k.length_mm;
          } else if constexpr (std::is_same_v<T, welds::LackOfFusion>) {
            // On the fusion face at its depth: no offset of its own.
            j["type"] = "lack_of_fusion";
            j["d_mm"] = d.d_mm;
            j["side"] = k.side;
            j["height_mm"] = k.height_mm;
            j["length_mm"] = k.length_mm;
          } else {
            j["type"] = "porosity";
            j["y_mm"] = d.y_mm;
            j["d_mm"] = d.d_mm;
            j["count"] = k.count;
            j["pore_diameter_mm"] = k.pore_diameter_mm;
            j["cluster_radius_mm"] = k.cluster_radius_mm;
            j["seed"] = k.seed;
          }
        },
        d.kind);
    out.push_back(std::move(j));
  }
  return out;
}

void ValidateWeldPart(const welds::WeldPart& part) {
  const welds::WeldGeometry geometry(part);
  welds::ValidateDefects(geometry);
}

std::string WeldPartFieldPointer(const std::string& field) {
  if (field == "part.shape") return "/shape/type";
  if (field == "part.bead.haz_width_mm") return "/haz_mm";
  if (field.starts_with("part.")) return FieldToPointer("", field.substr(5));
  if (field.starts_with("weld.")) return "/shape";
  return FieldToPointer("", field);
}

}  // namespace utcell::api
