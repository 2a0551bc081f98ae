#pragma once

// JSON ↔ the inspection members of a weld part (engine/welds/weld_part.h):
// the wall material, the bead, the defects in weld coordinates. One decoder
// for the two places that take them: a stored weld part (POST /api/v1/parts
// with a weld shape: "wall_mm", "material", "bead", "haz_mm", "defects") and
// a pulse_echo_weld job's inline "inspection" (docs/weld-inspection.md).

#include <cstddef>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/validate.h"
#include "engine/welds/weld_part.h"

namespace utcell::api {

/// Defects of one weld part (a job's inline inspection or a stored part).
inline constexpr std::size_t kMaxWeldDefects = 50;

/// The wall material at `pointer`: a name of welds::WallMaterialNames()
/// ("steel", "stainless_steel") or an object {"name", "longitudinal_m_per_s",
/// "shear_m_per_s", "density_kg_per_m3", "longitudinal_db_per_mm",
/// "shear_db_per_mm", "attenuation_ref_mhz" (5 by default),
/// "attenuation_exponent" (1)} checked by welds::ValidateWallMaterial.
/// Records errors under `pointer`; nullopt when absent or invalid.
std::optional<welds::WallMaterial> DecodeWallMaterial(
    Validator& v, const std::string& pointer, bool required);
/// Every member of the material (what DecodeWallMaterial reads back).
nlohmann::json WallMaterialJson(const welds::WallMaterial& m);

/// The bead at `pointer` (optional: members absent keep `bead`'s values):
/// cap_width_mm, root_width_mm, bevel_angle_deg, reinforcement_mm and, when
/// `with_haz`, haz_width_mm (a job's inline bead; a part gives its HAZ as
/// "haz_mm").
void DecodeWeldBead(Validator& v, const std::string& pointer, bool with_haz,
                    welds::WeldBead* bead);
nlohmann::json WeldBeadJson(const welds::WeldBead& bead, bool with_haz);

/// The defects at `pointer` (an optional array of at most kMaxWeldDefects):
/// each {"id", "type": side_drilled_hole | flat_bottom_hole | notch |
/// lack_of_fusion | porosity, "s_mm", "y_mm", "d_mm" and the type's members}
/// with the defaults of weld_part.h. Appended to `defects`.
void DecodeWeldDefects(Validator& v, const std::string& pointer,
                       std::vector<welds::WeldDefect>* defects);
/// Every member of each defect, with its type's members only (what
/// DecodeWeldDefects reads back to the same defects).
nlohmann::json WeldDefectsJson(const std::vector<welds::WeldDefect>& defects);

/// Checks a part as WeldGeometry and ValidateDefects do. Throws the engine's
/// InvalidArgument ("part.wall_mm", "part.defects[2].d_mm", ...).
void ValidateWeldPart(const welds::WeldPart& part);

/// An engine field of a weld part ("part.defects[2].d_mm", "part.wall_mm",
/// "part.bead.cap_width_mm", "part.material.shear_m_per_s", "part.shape") as
/// a pointer into a stored part's body ("/defects/2/d_mm", "/wall_mm",
/// "/bead/cap_width_mm", "/material/shear_m_per_s", "/shape/type";
/// part.bead.haz_width_mm is "/haz_mm").
std::string WeldPartFieldPointer(const std::string& field);

}  // namespace utcell::api
