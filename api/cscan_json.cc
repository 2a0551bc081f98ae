#include "api/cscan_json.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>

namespace utcell::api {
namespace {

double Rounded(double v, double step) { return std::round(v / step) * step; }

}  // namespace

namespace {

// Row r of the grid's "values".
nlohmann::json RowJson(const imaging::Cscan& cscan, int r) {
  nlohmann::json row = nlohmann::json::array();
  for (int c = 0; c < cscan.grid.width; ++c) {
    const double v = cscan.at(c, r);
    if (std::isfinite(v))
      row.push_back(Rounded(v, 1e-4));
    else
      row.push_back(nullptr);
  }
  return row;
}

// CscanJson without its values (null in their place).
nlohmann::json CscanJsonHead(const imaging::Cscan& cscan) {
  const imaging::GridSpec& g = cscan.grid;
  return {{"quantity", imaging::QuantityName(cscan.quantity)},
          {"unit", imaging::QuantityUnit(cscan.quantity)},
          {"u0_mm", g.u0_mm},
          {"v0_mm", g.v0_mm},
          {"pitch_u_mm", g.pitch_u_mm},
          {"pitch_v_mm", g.pitch_v_mm},
          {"width", g.width},
          {"height", g.height},
          {"values", nullptr}};
}

// CscanJson(cscan).dump() a piece at a time: the text before the values, each
// row's, the separators and the text after them.
template <typename F>
void ForEachJsonPiece(const imaging::Cscan& cscan, F&& piece) {
  // The members are sorted by name, so the values' null stands in one place
  // of the compact text, between the text before and after them.
  const std::string head = CscanJsonHead(cscan).dump();
  constexpr std::string_view kValues = "\"values\":null";
  const std::size_t at = head.find(kValues);
  if (at == std::string::npos)
    throw std::logic_error("CscanJson: no values member in its head");
  const std::size_t split = at + kValues.size() - 4;  // before "null"
  piece(std::string_view(head).substr(0, split));
  piece("[");
  for (int r = 0; r < cscan.grid.height; ++r) {
    if (r > 0) piece(",");
    piece(RowJson(cscan, r).dump());
  }
  piece("]");
  piece(std::string_view(head).substr(split + 4));
}

}  // namespace

nlohmann::json CscanJson(const imaging::Cscan& cscan) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < cscan.grid.height; ++r) rows.push_back(RowJson(cscan, r));
  nlohmann::json out = CscanJsonHead(cscan);
  out["values"] = std::move(rows);
  return out;
}

void WriteCscanJson(const imaging::Cscan& cscan, const imaging::TextSink& sink,
                    std::size_t piece_bytes) {
  std::string piece;
  piece.reserve(piece_bytes + 4096);
  ForEachJsonPiece(cscan, [&](std::string_view p) {
    piece += p;
    if (piece.size() >= piece_bytes) {
      sink(piece);
      piece.clear();
    }
  });
  if (!piece.empty()) sink(piece);
}

imaging::Cscan CscanFromJson(const nlohmann::json& json) {
  imaging::Cscan out;
  const std::string unit = json.at("unit").get<std::string>();
  if (json.at("quantity") == "tof")
    out.quantity = imaging::Quantity::kTimeOfFlightUs;
  else if (unit == "% FSH")
    out.quantity = imaging::Quantity::kAmplitudePercentFsh;
  else
    out.quantity = imaging::Quantity::kAmplitudeDb;
  out.grid.u0_mm = json.at("u0_mm").get<double>();
  out.grid.v0_mm = json.at("v0_mm").get<double>();
  out.grid.pitch_u_mm = json.at("pitch_u_mm").get<double>();
  out.grid.pitch_v_mm = json.at("pitch_v_mm").get<double>();
  out.grid.width = json.at("width").get<int>();
  out.grid.height = json.at("height").get<int>();
  const nlohmann::json& rows = json.at("values");
  if (!rows.is_array() || rows.size() != static_cast<size_t>(out.grid.height))
    throw std::invalid_argument("C-scan grid: rows do not match height");
  out.values.reserve(static_cast<size_t>(out.grid.width) * out.grid.height);
  for (const nlohmann::json& row : rows) {
    if (!row.is_array() || row.size() != static_cast<size_t>(out.grid.width))
      throw std::invalid_argument("C-scan grid: a row does not match width");
    for (const nlohmann::json& v : row)
      out.values.push_back(v.is_number()
                               ? v.get<double>()
                               : std::numeric_limits<double>::quiet_NaN());
  }
  return out;
}

nlohmann::json IndicationsJson(const imaging::IndicationReport& report) {
  nlohmann::json items = nlohmann::json::array();
  for (const imaging::Indication& i : report.items) {
    items.push_back(
        {{"center_mm", {i.center_u_mm, i.center_v_mm}},
         {"extent_mm", {i.extent_u_mm, i.extent_v_mm}},
         {"area_mm2", i.area_mm2},
         {"drop_db", i.drop_db},
         {"equivalent_diameter_mm", i.equivalent_diameter_mm},
         {"equivalent_diameter_6db_mm", i.equivalent_diameter_6db_mm},
         {"moment_diameter_mm", i.moment_diameter_mm},
         {"integrated_loss_mm2", i.integrated_loss_mm2},
         {"area_threshold_mm2", i.area_threshold_mm2},
         {"area_6db_mm2", i.area_6db_mm2},
         {"cells", i.cells},
         {"truncated", i.truncated}});
  }
  return {{"reference_db", report.reference}, {"items", std::move(items)}};
}

std::optional<imaging::Quantity> ParseCscanQuantity(const std::string& name) {
  if (name == "amplitude") return imaging::Quantity::kAmplitudeDb;
  if (name == "tof") return imaging::Quantity::kTimeOfFlightUs;
  return std::nullopt;
}

}  // namespace utcell::api
