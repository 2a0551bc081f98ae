#include "api/probe_routes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <optional>
#include <string>
#include <vector>

#include "api/openapi.h"
#include "api/problem.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "engine/imaging/beam_image.h"
#include "engine/imaging/plot.h"
#include "engine/ultrasound/beam.h"
#include "engine/ultrasound/materials.h"

namespace utcell::api {

namespace {

constexpr int kDefaultPoints = 201;
constexpr int kMaxPoints = 2000;
constexpr int kDefaultWidthPx = 900;
constexpr double kMaxDistanceMm = 100000.0;  // 100 m: beyond any immersion tank

/// Everything a beam request says, after defaults: the two responses depend on
/// this and on nothing else.
struct BeamQuery {
  ultrasound::Probe probe;
  const ultrasound::Material* medium = nullptr;
  double tolerance_db = ultrasound::kOptimalWaterPathToleranceDb;
  double z_max_mm = 0.0;
  int points = kDefaultPoints;
  // Picture only.
  double z_min_mm = 0.0;
  double half_width_mm = 0.0;
  std::string palette_name = "viridis";
  imaging::Palette palette = imaging::Palette::kViridis;
  int width_px = kDefaultWidthPx;
};

std::string MaterialList() {
  std::string list;
  for (const auto& name : ultrasound::MaterialNames()) {
    list += (list.empty() ? "" : ", ") + name;
  }
  return list;
}

BeamQuery ReadBeamQuery(const Request& request, bool picture) {
  BeamQuery q;
  // Required numbers first; ValidateProbe then owns the physical range, so the
  // bounds here only keep non-positive values out with a clear message.
  auto f = QueryNumber(request, "frequency_mhz", {.exclusive_min = 0.0});
  auto d = QueryNumber(request, "element_diameter_mm", {.exclusive_min = 0.0});
  if (!f) {
    throw ApiError::Unprocessable("/query/frequency_mhz",
                                  "is required (MHz, e.g. 2.25)");
  }
  if (!d) {
    throw ApiError::Unprocessable("/query/element_diameter_mm",
                                  "is required (mm, e.g. 12.7)");
  }
  q.probe.frequency_mhz = *f;
  q.probe.element_diameter_mm = *d;
  ultrasound::ValidateProbe(q.probe);

  const std::string medium = request.Query("medium").value_or("water");
  q.medium = ultrasound::FindMaterial(medium);
  if (!q.medium) {
    throw ApiError::Unprocessable(
        "/query/medium", "unknown medium '" + medium +
                             "'; the built-in media are " + MaterialList());
  }

  if (auto t = QueryNumber(request, "tolerance_db",
                           {.max = 20.0, .exclusive_min = 0.0})) {
    if (!(*t < 20.0)) {
      throw ApiError::Unprocessable("/query/tolerance_db",
                                    "must be below 20 dB");
    }
    q.tolerance_db = *t;
  }

  const double near_field_mm =
      ultrasound::NearFieldLengthMm(q.probe, *q.medium);
  const double wavelength_mm =
      q.medium->velocity_mm_per_us() / q.probe.frequency_mhz;
  // Two and a half near fields show the focus and the start of the far field
  // (seed 000 Fig. 12: 150 mm for N = 61 mm); tiny pistons get ten wavelengths.
  q.z_max_mm = std::min(kMaxDistanceMm,
                        std::max(2.5 * near_field_mm, 10.0 * wavelength_mm));
  if (auto z = QueryNumber(request, "z_max_mm",
                           {.max = kMaxDistanceMm, .exclusive_min = 0.0})) {
    q.z_max_mm = *z;
  }
  if (auto n = QueryNumber(request, "points",
                           {.min = 2, .max = kMaxPoints, .integer = true})) {
    q.points = static_cast<int>(*n);
  }

  if (!picture) return q;
  q.z_min_mm = std::min(0.08 * near_field_mm, 0.1 * q.z_max_mm);
  if (auto z = QueryNumber(request, "z_min_mm", {.min = 0.0})) {
    if (!(*z < q.z_max_mm)) {
      throw ApiError::Unprocessable("/query/z_min_mm",
                                    "must be below z_max_mm");
    }
    q.z_min_mm = *z;
  }
  q.half_width_mm = 1.2 * q.probe.element_diameter_mm;
  if (auto h = QueryNumber(request, "half_width_mm",
                           {.max = 10000.0, .exclusive_min = 0.0})) {
    q.half_width_mm = *h;
  }
  if (auto p = request.Query("palette")) {
    q.palette = imaging::ParsePalette(*p);
    q.palette_name = *p == "gray" ? "grey" : *p;
  }
  if (auto w = QueryNumber(request, "width",
                           {.min = 200, .max = 4000, .integer = true})) {
    q.width_px = static_cast<int>(*w);
  }
  return q;
}

// The canonical text of the resolved query: the picture's identity.
std::string PictureKey(const BeamQuery& q) {
  char buf[512];
  std::snprintf(buf, sizeof buf,
                "beam.png/1|%.17g|%.17g|%s|%.17g|%.17g|%.17g|%s|%d",
                q.probe.frequency_mhz, q.probe.element_diameter_mm,
                q.medium->name.c_str(), q.z_min_mm, q.z_max_mm, q.half_width_mm,
                q.palette_name.c_str(), q.width_px);
  return buf;
}

// FNV-1a, 64 bit: stable across builds and processes, unlike std::hash.
std::string StrongETag(std::string_view key) {
  uint64_t h = 14695981039346656037ull;
  for (unsigned char c : key) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "\"beam-%016llx\"",
                static_cast<unsigned long long>(h));
  return buf;
}

nlohmann::json BeamJson(const BeamQuery& q) {
  const ultrasound::Material& medium = *q.medium;
  const ultrasound::MgbBeam beam(q.probe, medium);
  const double near_field = ultrasound::NearFieldLengthMm(q.probe, medium);
  const double last_max = ultrasound::LastOnAxisMaximumMm(q.probe, medium);
  const ultrasound::WaterPathWindow window =
      ultrasound::OptimalWaterPath(q.probe, medium, q.tolerance_db);

  nlohmann::json body;
  body["frequency_mhz"] = q.probe.frequency_mhz;
  body["element_diameter_mm"] = q.probe.element_diameter_mm;
  body["medium"] = {
      {"name", medium.name},
      {"velocity_m_per_s", medium.velocity_m_per_s},
      {"density_kg_per_m3", medium.density_kg_per_m3},
  };
  body["wavelength_mm"] = beam.wavelength_mm();
  body["near_field_mm"] = near_field;
  body["last_maximum_mm"] = last_max;
  body["rayleigh_distance_mm"] = beam.rayleigh_distance_mm();
  body["tolerance_db"] = q.tolerance_db;
  body["optimal_water_path_mm"] = {window.lo_mm, window.hi_mm};
  body["peak_mm"] = window.peak_mm;
  // Beam width where the probe is meant to work; a piston too small for a
  // near-field maximum has none there.
  if (window.peak_mm > 0.0) {
    body["beam_diameter_6db_mm"] =
        ultrasound::BeamDiameterMm(beam, beam.Plane(window.peak_mm), 6.0);
  } else {
    body["beam_diameter_6db_mm"] = nullptr;
  }
  body["pressure_normalisation"] = "|p| / (rho c v0); the piston's peak is 2";

  nlohmann::json on_axis = nlohmann::json::array();
  const double dz = q.z_max_mm / (q.points - 1);
  for (int i = 0; i < q.points; ++i) {
    const double z = i == q.points - 1 ? q.z_max_mm : i * dz;
    on_axis.push_back({{"z_mm", z},
                       {"pressure", std::abs(ultrasound::ExactOnAxisPressure(
                                        q.probe, medium, z))},
                       {"pressure_mgb", std::abs(beam.Pressure(0.0, 0.0, z))}});
  }
  body["on_axis"] = std::move(on_axis);
  return body;
}

std::vector<QueryParam> BeamQueryParams(bool picture) {
  std::vector<QueryParam> params = {
      {"frequency_mhz", "number", "Centre frequency, 0.1–100 MHz", true, 2.25},
      {"element_diameter_mm", "number", "Element diameter, 0.5–100 mm", true,
       12.7},
      {"medium", "string",
       "Coupling medium, a library material: water (default), pmma, gfrp, "
       "aluminium, steel, ...",
       false, "water"},
      {"z_max_mm", "number",
       "Furthest distance along the axis (default 2.5 near fields), <= 100 m",
       false, 150},
      {"points", "integer", "On-axis samples, 2–2000 (default 201)", false,
       101},
      {"tolerance_db", "number",
       "Drop from the peak that bounds the optimal water path, (0, 20) dB "
       "(default 0.2)",
       false, 0.2},
  };
  if (picture) {
    params.push_back({"z_min_mm", "number",
                      "Nearest distance shown (default 0.08 near fields)",
                      false, 5});
    params.push_back({"half_width_mm", "number",
                      "Lateral half width shown (default 1.2 diameters)", false,
                      15});
    params.push_back({"palette",
                      "string",
                      "Colour map (default viridis)",
                      false,
                      "viridis",
                      {"paper", "viridis", "grey"}});
    params.push_back({"width", "integer",
                      "Width of the data region, 200–4000 px", false, 400});
  }
  return params;
}

Response BeamResponse(const Request& request) {
  return Response::Json(200, BeamJson(ReadBeamQuery(request, false)));
}

Response BeamPngResponse(const Request& request) {
  const BeamQuery q = ReadBeamQuery(request, true);
  const std::string etag = StrongETag(PictureKey(q));
  const char* cache = "public, max-age=86400";
  if (IfNoneMatchMatches(request.Header("If-None-Match"), etag)) {
    Response r;
    r.status = 304;
    r.content_type = "image/png";
    r.With("ETag", etag).With("Cache-Control", cache);
    return r;
  }
  imaging::BeamFieldSpec spec;
  spec.probe = q.probe;
  spec.medium = *q.medium;
  spec.z_min_mm = q.z_min_mm;
  spec.z_max_mm = q.z_max_mm;
  spec.half_width_mm = q.half_width_mm;
  // About one sample per 1.5 px of the data region along each side (the
  // picture keeps the mm aspect ratio), bounded so the cost stays small.
  const double z_span = q.z_max_mm - q.z_min_mm;
  const double x_span = 2.0 * q.half_width_mm;
  const double px_per_mm = q.width_px / std::max(z_span, x_span);
  auto samples = [](double px) {
    return static_cast<int>(std::clamp(std::lround(px / 1.5), 16L, 1000L));
  };
  spec.z_samples = samples(z_span * px_per_mm);
  spec.x_samples = samples(x_span * px_per_mm);
  const std::vector<std::uint8_t> png =
      imaging::BeamFieldPng(spec, q.palette, q.width_px);
  Response r =
      Response::Bytes(200, "image/png", std::string(png.begin(), png.end()));
  r.With("ETag", etag).With("Cache-Control", cache);
  return r;
}

// Engine errors about a query parameter keep their name; MapException puts the
// pointer under /query so the client sees which parameter to fix.
Response UnderQuery(const Request& request,
                    Response (*handler)(const Request&)) {
  try {
    return handler(request);
  } catch (...) {
    return MapException(std::current_exception(), request.path, "/query");
  }
}

}  // namespace

bool IfNoneMatchMatches(std::string_view header, std::string_view etag) {
  auto opaque = [](std::string_view tag) {
    if (tag.starts_with("W/")) tag.remove_prefix(2);
    return tag;
  };
  const std::string_view want = opaque(etag);
  size_t i = 0;
  while (i < header.size()) {
    size_t j = header.find(',', i);
    if (j == std::string_view::npos) j = header.size();
    std::string_view item = header.substr(i, j - i);
    while (!item.empty() && (item.front() == ' ' || item.front() == '\t')) {
      item.remove_prefix(1);
    }
    while (!item.empty() && (item.back() == ' ' || item.back() == '\t')) {
      item.remove_suffix(1);
    }
    if (item == "*" || (!item.empty() && opaque(item) == want)) return true;
    i = j + 1;
  }
  return false;
}

namespace {

/// GET /api/v1/probes/beam
RouteDoc GetBeamDoc() {
  using schema::Number;
  return {
      .summary =
          "Near field, optimal water path and on-axis pressure of an "
          "unfocused circular probe",
      .tag = "probes",
      .query = BeamQueryParams(false),
      .responses = {
          {200, "The beam figures; pressures are |p| / (rho c v0)",
           "application/json",
           schema::Object(
               {{"near_field_mm", Number("Near-field length N", "mm")},
                {"last_maximum_mm",
                 Number("Distance of the last on-axis maximum", "mm")},
                {"peak_mm", Number("Distance of the on-axis peak", "mm")},
                {"wavelength_mm", Number("Wavelength in the medium", "mm")},
                {"rayleigh_distance_mm", Number("Rayleigh distance", "mm")},
                {"tolerance_db",
                 Number("Drop that bounds the optimal water path", "dB")},
                {"beam_diameter_6db_mm",
                 schema::Nullable(Number(
                     "-6 dB beam diameter at the peak; null where the beam "
                     "has none",
                     "mm"))},
                {"pressure_normalisation",
                 schema::String("How the pressures are normalised")},
                {"optimal_water_path_mm",
                 schema::Vector(2, "[lo, hi] optimal water path", "mm")},
                {"on_axis",
                 schema::Array(schema::Object(
                     {{"z_mm", Number("Distance from the probe", "mm")},
                      {"pressure",
                       Number("|p| / (rho c v0), exact piston solution")},
                      {"pressure_mgb", Number("|p| / (rho c v0), "
                                              "multi-Gaussian beam model")}},
                     {"z_mm", "pressure"}))}},
               {"near_field_mm", "last_maximum_mm", "optimal_water_path_mm",
                "on_axis"})},
          {422,
           "A query parameter is missing, not a number, out of range, "
           "or names an unknown medium",
           "application/problem+json"}}};
}

Response GetBeam(ApiContext&, Request& request) {
  return UnderQuery(request, BeamResponse);
}

/// GET /api/v1/probes/beam.png
RouteDoc GetBeamPngDoc() {
  return {
      .summary =
          "Picture of the probe's sound field |p| in the x–z plane "
          "(seed 000 Fig. 12)",
      .tag = "probes",
      .query = BeamQueryParams(true),
      .responses = {
          {200,
           "PNG; cacheable for a day, with an ETag that depends "
           "only on the query",
           "image/png",
           {{"type", "string"}, {"contentMediaType", "image/png"}}},
          {304, "Not modified (If-None-Match matched the ETag)", ""},
          {422, "A query parameter is invalid", "application/problem+json"}}};
}

Response GetBeamPng(ApiContext&, Request& request) {
  return UnderQuery(request, BeamPngResponse);
}

}  // namespace

void RegisterProbeRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"GET", "/api/v1/probes/beam", GetBeamDoc(), GetBeam},
                {"GET", "/api/v1/probes/beam.png", GetBeamPngDoc(), GetBeamPng},
            });
}

}  // namespace utcell::api
