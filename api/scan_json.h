#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "api/validate.h"
#include "engine/parts/part.h"
#include "engine/planning/estimate.h"
#include "engine/planning/raster.h"

namespace utcell::api {

/// The "scan" and "ultrasound" blocks of a job request (shared/API.md "Scan
/// jobs"), decoded against the part they scan.
struct ScanRequest {
  std::string surface;
  planning::RasterSpec raster;
  double speed_mm_per_s = 50.0;
  planning::DigitizerSettings digitizer;
  bool x_axis_constraint = true;
};

/// Decodes and checks the scan of `request` on `part`: every field with its
/// pointer (unknown members refused), the surface named among the part's, the
/// region inside the surface. Returns nullopt after recording errors in `v`.
std::optional<ScanRequest> DecodeScan(Validator& v,
                                      const nlohmann::json& request,
                                      const parts::Part& part);

/// The estimate as the API reports it: {"points", "lines", "ascan_bytes",
/// "cell_time_s", "path_length_mm", ...}; counts are integers, except for a
/// raster of more than 10^7 lines: numbers (up to DBL_MAX) and
/// "approximate": true.
nlohmann::json EstimateJson(const planning::RasterEstimate& estimate);

/// Estimates the scan and checks it against the limits; throws ApiError 422
/// with the estimate as a member when it exceeds them. Returns the estimate.
planning::RasterEstimate EstimateAndCheck(
    const ScanRequest& scan, const parts::Part& part,
    const planning::EstimateLimits& limits);

}  // namespace utcell::api
