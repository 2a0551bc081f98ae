#pragma once

#include <cstdint>
#include <string>

#include "engine/core/errors.h"
#include "engine/parts/surface.h"
#include "engine/planning/raster.h"

namespace utcell::planning {

/// Digitizer settings that size an A-scan: samples = round(rate × length).
struct DigitizerSettings {
  double sample_rate_mhz = 50.0;
  double record_length_us = 20.0;
};

/// Counts before any work; computed in O(lines) without allocating the points,
/// in doubles so that no spec overflows them: exact integers up to 2^53 (every
/// raster within the limits), and a figure saturated at DBL_MAX instead of
/// +inf. `exact` is false for a raster of more than 10^7 lines, which is
/// estimated from a few sampled lines in O(1) (it exceeds any limit anyway).
struct RasterEstimate {
  double points = 0;       // triggering points = A-scans
  double lead_points = 0;  // non-triggering lead-in/lead-out points
  double lines = 0;
  double scan_length_mm = 0.0;  // along the lines (triggering part)
  double path_length_mm = 0.0;  // lines + leads + moves between lines
  double cell_time_s = 0.0;     // path_length_mm / speed_mm_per_s
  double samples_per_ascan = 0;
  double ascan_bytes = 0;  // samples × 2 bytes (int16) × points
  bool exact = true;
};

/// Estimates a raster at `speed_mm_per_s`. Moves between lines are straight
/// chords from one line's last point to the next line's first; with leads the
/// chord is still taken between the triggering ends (the leads are counted as
/// their own length), so with leads path_length_mm may differ from the planned
/// path by less than lead_in + lead_out per move. Past 10^7 lines the figures
/// come from the mean of 5 sampled lines (exact = false). Throws like
/// ResolveRasterUnlimited and InvalidArgument("speed_mm_per_s" /
/// "sample_rate_mhz" / "record_length_us") unless finite and > 0.
RasterEstimate EstimateRaster(const parts::Surface& surface,
                              const RasterSpec& spec, double speed_mm_per_s,
                              const DigitizerSettings& digitizer);

/// Configured limits of a job.
struct EstimateLimits {
  std::int64_t max_points = 5'000'000;
  std::int64_t max_ascan_bytes = std::int64_t{8} << 30;  // 8 GiB
};

/// Thrown by CheckEstimate: an InvalidArgument (so api/ answers 422) that
/// carries the estimate for the response body. field(): "scan" (points) or
/// "ultrasound" (bytes).
class EstimateExceedsLimits : public InvalidArgument {
 public:
  EstimateExceedsLimits(std::string field, const std::string& message,
                        const RasterEstimate& estimate)
      : InvalidArgument(std::move(field), message), estimate_(estimate) {}
  const RasterEstimate& estimate() const noexcept { return estimate_; }

 private:
  RasterEstimate estimate_;
};

/// Throws EstimateExceedsLimits when the estimate's points or A-scan bytes
/// exceed the limits; the message gives the figure, the limit and what to
/// change.
void CheckEstimate(const RasterEstimate& estimate,
                   const EstimateLimits& limits);

}  // namespace utcell::planning
