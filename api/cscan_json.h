#pragma once

// C-scan grids and indications in the API's JSON form (shared/API.md
// "Results of a completed job").

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>

#include "engine/imaging/cscan.h"
#include "engine/imaging/indications.h"

namespace utcell::api {

/// {"quantity", "unit", "u0_mm", "v0_mm", "pitch_u_mm", "pitch_v_mm",
/// "width", "height", "values": [[...], ...]} with rows = v and null for a
/// cell without data. Values are rounded to 1e-4 of their unit.
nlohmann::json CscanJson(const imaging::Cscan& cscan);
/// CscanJson(cscan).dump() in pieces of `piece_bytes` to piece_bytes plus a
/// row, never whole, for a store that takes a blob in pieces. What the sink
/// throws passes through.
void WriteCscanJson(const imaging::Cscan& cscan, const imaging::TextSink& sink,
                    std::size_t piece_bytes = std::size_t{1} << 20);

/// The inverse (null → NaN). Throws std::invalid_argument for a document
/// that is not a C-scan grid (wrong sizes or members).
imaging::Cscan CscanFromJson(const nlohmann::json& json);

/// {"reference_db", "items": [{"center_mm", "extent_mm", "area_mm2",
/// "drop_db", "equivalent_diameter_mm", "equivalent_diameter_6db_mm", ...}]}.
nlohmann::json IndicationsJson(const imaging::IndicationReport& report);

/// "amplitude" | "tof" → the stored grid's quantity; nullopt otherwise.
std::optional<imaging::Quantity> ParseCscanQuantity(const std::string& name);

}  // namespace utcell::api
