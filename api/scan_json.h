#pragma once

#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "api/job_spec.h"
#include "api/validate.h"
#include "engine/parts/part.h"
#include "engine/planning/estimate.h"
#include "engine/planning/raster.h"

namespace utcell::api {

/// Checks a decoded scan against the part it scans: the surface named among
/// the part's, the region inside the surface. Records each problem in `v`
/// with its pointer (under /scan); returns whether there was none.
bool CheckScanOnPart(Validator& v, const ScanSpec& scan,
                     const parts::Part& part);

/// The estimate as the API reports it: {"points", "lines", "ascan_bytes",
/// "cell_time_s", "path_length_mm", ...}; counts are integers, except for a
/// raster of more than 10^7 lines: numbers (up to DBL_MAX) and
/// "approximate": true.
nlohmann::json EstimateJson(const planning::RasterEstimate& estimate);

/// Estimates the scan of `spec` (checked on `part`) and checks it against the
/// limits; throws ApiError 422 with the estimate as a member when it exceeds
/// them. Returns the estimate.
planning::RasterEstimate EstimateAndCheck(
    const PlanJobSpec& spec, const parts::Part& part,
    const planning::EstimateLimits& limits);

}  // namespace utcell::api
