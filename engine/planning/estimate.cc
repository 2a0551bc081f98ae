#include "engine/planning/estimate.h"

#include <array>
#include <cmath>
#include <span>
#include <string>

namespace utcell::planning {
namespace {

void RequirePositive(double x, const char* field) {
  if (!std::isfinite(x) || x <= 0.0) {
    throw InvalidArgument(field, std::string(field) + " = " +
                                     std::to_string(x) +
                                     " must be finite and > 0");
  }
}

}  // namespace

RasterEstimate EstimateRaster(const parts::Surface& surface,
                              const RasterSpec& spec, double speed_mm_per_s,
                              const DigitizerSettings& digitizer) {
  RequirePositive(speed_mm_per_s, "speed_mm_per_s");
  RequirePositive(digitizer.sample_rate_mhz, "sample_rate_mhz");
  RequirePositive(digitizer.record_length_us, "record_length_us");
  const RasterLayout layout = ResolveRaster(surface, spec);
  RasterEstimate e;
  e.lines = layout.line_count;
  Eigen::Vector3d previous_end = Eigen::Vector3d::Zero();
  std::array<parts::LineSample, 2> ends;
  for (std::int64_t k = 0; k < layout.line_count; ++k) {
    const double fixed = layout.LineFixed(k);
    const double length = surface.LineLength(
        layout.scan_axis, fixed, layout.scan_from_mm, layout.scan_to_mm);
    const std::int64_t n =
        PointsOnLine(length, spec.sampling_pitch_mm, layout.lines_closed);
    e.points += n;
    // The travelled length: a closed loop stops one spacing before its seam.
    const double travelled =
        layout.lines_closed
            ? length * static_cast<double>(n - 1) / static_cast<double>(n)
            : length;
    e.scan_length_mm += travelled;
    e.path_length_mm += travelled;
    if (n > 1) {
      const double h = layout.lines_closed
                           ? length / static_cast<double>(n)
                           : length / static_cast<double>(n - 1);
      for (double lead : {spec.lead_in_mm, spec.lead_out_mm}) {
        if (lead <= 0.0) continue;
        const auto c = static_cast<std::int64_t>(std::ceil(lead / h - 1e-9));
        e.lead_points += c;
        e.path_length_mm += static_cast<double>(c) * h;
      }
    }
    // Line ends for the move from the previous line.
    double to = layout.scan_to_mm;
    if (layout.lines_closed) {
      to = layout.scan_from_mm + (layout.scan_to_mm - layout.scan_from_mm) *
                                     static_cast<double>(n - 1) /
                                     static_cast<double>(n);
    }
    surface.SampleLine(layout.scan_axis, fixed, layout.scan_from_mm, to, false,
                       std::span<parts::LineSample>(ends));
    const bool reversed = spec.pattern == RasterPattern::kZigzag && k % 2 == 1;
    const Eigen::Vector3d& start = reversed ? ends[1].p_W : ends[0].p_W;
    const Eigen::Vector3d& end = reversed ? ends[0].p_W : ends[1].p_W;
    if (k > 0) e.path_length_mm += (start - previous_end).norm();
    previous_end = end;
  }
  e.cell_time_s = e.path_length_mm / speed_mm_per_s;
  e.samples_per_ascan = static_cast<std::int64_t>(
      std::llround(digitizer.sample_rate_mhz * digitizer.record_length_us));
  e.ascan_bytes = e.samples_per_ascan * 2 * e.points;
  return e;
}

void CheckEstimate(const RasterEstimate& e, const EstimateLimits& limits) {
  if (e.points > limits.max_points) {
    throw EstimateExceedsLimits(
        "scan",
        "the scan has " + std::to_string(e.points) +
            " points, more than the limit of " +
            std::to_string(limits.max_points) +
            "; use larger step or sampling pitches or a smaller region",
        e);
  }
  if (e.ascan_bytes > limits.max_ascan_bytes) {
    throw EstimateExceedsLimits(
        "ultrasound",
        "the scan's A-scans take " + std::to_string(e.ascan_bytes) +
            " bytes, more than the limit of " +
            std::to_string(limits.max_ascan_bytes) +
            "; shorten record_length_us, lower sample_rate_mhz or scan fewer "
            "points",
        e);
  }
}

}  // namespace utcell::planning
