#include "api/scan_json.h"

#include <cmath>
#include <cstdint>

#include "api/problem.h"
#include "engine/geometry/errors.h"

namespace utcell::api {

std::optional<ScanRequest> DecodeScan(Validator& v,
                                      const nlohmann::json& request,
                                      const parts::Part& part) {
  size_t errors_before = v.errors().size();
  ScanRequest out;
  v.Object("/scan");
  v.RejectUnknown(
      "/scan", {"surface", "region_mm", "pattern", "scan_axis", "step_pitch_mm",
                "sampling_pitch_mm", "speed_mm_per_s", "lead_in_mm",
                "lead_out_mm", "x_axis_constraint"});
  auto surface = v.String("/scan/surface");
  const parts::Surface* s = nullptr;
  if (surface) {
    s = part.FindSurface(*surface);
    if (!s) {
      std::string names;
      for (const auto& n : part.SurfaceNames())
        names += (names.empty() ? "" : ", ") + n;
      v.Error("/scan/surface", "part '" + part.name() + "' has no surface '" +
                                   *surface + "' (its surfaces: " + names +
                                   ")");
    } else {
      out.surface = *surface;
    }
  }
  auto pattern = v.Enum("/scan/pattern", {"zigzag", "oneway"}, false);
  out.raster.pattern = pattern.value_or("zigzag") == "oneway"
                           ? planning::RasterPattern::kOneWay
                           : planning::RasterPattern::kZigzag;
  auto axis = v.Enum("/scan/scan_axis", {"u", "v"}, false);
  out.raster.scan_axis = axis.value_or("u") == "v" ? planning::ScanAxis::kV
                                                   : planning::ScanAxis::kU;
  const NumberRule positive{.max = 1e5, .exclusive_min = 0};
  auto step = v.Number("/scan/step_pitch_mm", positive);
  auto sampling = v.Number("/scan/sampling_pitch_mm", positive);
  auto speed = v.Number("/scan/speed_mm_per_s",
                        {.max = 2000, .exclusive_min = 0}, false);
  auto lead_in = v.Number("/scan/lead_in_mm", {.min = 0, .max = 1000}, false);
  auto lead_out = v.Number("/scan/lead_out_mm", {.min = 0, .max = 1000}, false);
  if (auto c = v.Bool("/scan/x_axis_constraint", false))
    out.x_axis_constraint = *c;
  if (step) out.raster.step_pitch_mm = *step;
  if (sampling) out.raster.sampling_pitch_mm = *sampling;
  if (speed) out.speed_mm_per_s = *speed;
  if (lead_in) out.raster.lead_in_mm = *lead_in;
  if (lead_out) out.raster.lead_out_mm = *lead_out;
  if (v.Object("/scan/region_mm", false)) {
    v.RejectUnknown("/scan/region_mm", {"u", "v"});
    auto u = v.Vector("/scan/region_mm/u", 2);
    auto vv = v.Vector("/scan/region_mm/v", 2);
    if (u && vv && s) {
      auto b = s->bounds();
      auto check = [&](const std::string& p, const std::vector<double>& r,
                       double lo, double hi) {
        const double tol = 1e-9;
        if (!(r[0] < r[1])) {
          v.Error(p, "must be [min, max] with min < max");
        } else if (r[0] < lo - tol || r[1] > hi + tol) {
          v.Error(p, "must lie inside the surface's range [" +
                         std::to_string(lo) + ", " + std::to_string(hi) +
                         "] mm");
        }
      };
      check("/scan/region_mm/u", *u, b.u_min_mm, b.u_max_mm);
      check("/scan/region_mm/v", *vv, b.v_min_mm, b.v_max_mm);
      out.raster.region_mm =
          planning::UvRegion{(*u)[0], (*u)[1], (*vv)[0], (*vv)[1]};
    }
  }
  if (v.Object("/ultrasound", false)) {
    auto rate = v.Number("/ultrasound/sample_rate_mhz",
                         {.max = 250, .exclusive_min = 0}, false);
    auto length = v.Number("/ultrasound/record_length_us",
                           {.max = 1000, .exclusive_min = 0}, false);
    if (rate) out.digitizer.sample_rate_mhz = *rate;
    if (length) out.digitizer.record_length_us = *length;
  }
  (void)request;
  if (v.errors().size() != errors_before) return std::nullopt;
  return out;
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
    const ScanRequest& scan, const parts::Part& part,
    const planning::EstimateLimits& limits) {
  planning::RasterEstimate estimate;
  try {
    estimate =
        planning::EstimateRaster(part.GetSurface(scan.surface), scan.raster,
                                 scan.speed_mm_per_s, scan.digitizer);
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
