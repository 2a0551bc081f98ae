#include "api/scan_json.h"

#include <cmath>
#include <cstdint>

#include "api/problem.h"
#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::api {

bool CheckScanOnPart(Validator& v, const ScanSpec& scan,
                     const parts::Part& part) {
  // A scan or surface that did not decode has been reported already.
  for (const FieldError& e : v.errors())
    if (e.pointer == "/scan" || e.pointer == "/scan/surface") return false;
  const parts::Surface* s = part.FindSurface(scan.surface);
  if (!s) {
    std::string names;
    for (const auto& n : part.SurfaceNames())
      names += (names.empty() ? "" : ", ") + n;
    v.Error("/scan/surface", "part '" + part.name() + "' has no surface '" +
                                 scan.surface + "' (its surfaces: " + names +
                                 ")");
    return false;
  }
  if (!scan.raster.region_mm) return true;
  const planning::UvRegion& r = *scan.raster.region_mm;
  const parts::UvBounds b = s->bounds();
  bool ok = true;
  const auto check = [&](const char* p, double lo_mm, double hi_mm, double lo,
                         double hi) {
    constexpr double kTolerance = 1e-9;
    if (lo_mm < lo - kTolerance || hi_mm > hi + kTolerance) {
      v.Error(p, "must lie inside the surface's range [" + FormatNumber(lo) +
                     ", " + FormatNumber(hi) + "] mm");
      ok = false;
    }
  };
  check("/scan/region_mm/u", r.u_min_mm, r.u_max_mm, b.u_min_mm, b.u_max_mm);
  check("/scan/region_mm/v", r.v_min_mm, r.v_max_mm, b.v_min_mm, b.v_max_mm);
  return ok;
}

namespace {

// A count as a JSON integer while a double holds it exactly (every raster
// within the limits), else as a number (a raster of billions of lines).
nlohmann::json CountJson(double x) {
  constexpr double kExact = 9007199254740992.0;  // 2^53
  if (x <= kExact && x == std::floor(x)) return static_cast<std::int64_t>(x);
  return x;
}

}  // namespace

nlohmann::json EstimateJson(const planning::RasterEstimate& e) {
  nlohmann::json out = {{"points", CountJson(e.points)},
                        {"lead_points", CountJson(e.lead_points)},
                        {"lines", CountJson(e.lines)},
                        {"scan_length_mm", e.scan_length_mm},
                        {"path_length_mm", e.path_length_mm},
                        {"cell_time_s", e.cell_time_s},
                        {"samples_per_ascan", CountJson(e.samples_per_ascan)},
                        {"ascan_bytes", CountJson(e.ascan_bytes)}};
  if (!e.exact) out["approximate"] = true;
  return out;
}

planning::RasterEstimate EstimateAndCheck(
    const PlanJobSpec& spec, const parts::Part& part,
    const planning::EstimateLimits& limits) {
  planning::RasterEstimate estimate;
  try {
    estimate = planning::EstimateRaster(
        part.GetSurface(spec.scan.surface), spec.scan.raster,
        spec.scan.speed_mm_per_s, spec.ultrasound.digitizer);
    planning::CheckEstimate(estimate, limits);
  } catch (const planning::EstimateExceedsLimits& e) {
    throw ApiError::Unprocessable("/" + e.field(), e.what())
        .WithMember("estimate", EstimateJson(e.estimate()));
  } catch (const utcell::InvalidArgument& e) {
    throw ApiError::Unprocessable(FieldToPointer("/scan", e.field()), e.what());
  }
  return estimate;
}

}  // namespace utcell::api
