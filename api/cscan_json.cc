#include "api/cscan_json.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace utcell::api {
namespace {

double Rounded(double v, double step) { return std::round(v / step) * step; }

}  // namespace

nlohmann::json CscanJson(const imaging::Cscan& cscan) {
  const imaging::GridSpec& g = cscan.grid;
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < g.height; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < g.width; ++c) {
      const double v = cscan.at(c, r);
      if (std::isfinite(v))
        row.push_back(Rounded(v, 1e-4));
      else
        row.push_back(nullptr);
    }
    rows.push_back(std::move(row));
  }
  return {{"quantity", imaging::QuantityName(cscan.quantity)},
          {"unit", imaging::QuantityUnit(cscan.quantity)},
          {"u0_mm", g.u0_mm},
          {"v0_mm", g.v0_mm},
          {"pitch_u_mm", g.pitch_u_mm},
          {"pitch_v_mm", g.pitch_v_mm},
          {"width", g.width},
          {"height", g.height},
          {"values", std::move(rows)}};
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
