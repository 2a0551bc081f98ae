#include "engine/planning/estimate.h"

#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <span>
#include <string>

#include "engine/core/require.h"

namespace utcell::planning {
namespace {

// +inf (a product of huge counts) becomes DBL_MAX: the figure stays a JSON
// number and still compares above every limit.
double Saturate(double x) {
  return std::isfinite(x) ? x : std::numeric_limits<double>::max();
}

// A count for a message: an integer while it is one, else 3 digits.
std::string Count(double x) {
  char buf[64];
  if (x < 1e15) {
    std::snprintf(buf, sizeof buf, "%.0f", x);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", x);
  }
  return buf;
}

double LeadPoints(double lead_mm, double spacing_mm) {
  if (lead_mm <= 0.0) return 0.0;
  return std::ceil(lead_mm / spacing_mm - 1e-9);
}

// More than 10^7 lines: counting line by line would take seconds, and such a
// raster exceeds every limit; the mean of a few lines gives its magnitude.
void EstimateCoarse(const parts::Surface& surface, const RasterSpec& spec,
                    const RasterLayout& layout, RasterEstimate& e) {
  constexpr int kSampled = 5;
  double length_sum = 0.0;
  for (int i = 0; i < kSampled; ++i) {
    const double fixed =
        layout.fixed_from_mm + (layout.fixed_to_mm - layout.fixed_from_mm) *
                                   static_cast<double>(i) / (kSampled - 1);
    length_sum += surface.LineLength(layout.scan_axis, fixed,
                                     layout.scan_from_mm, layout.scan_to_mm);
  }
  const double length = length_sum / kSampled;
  const double n =
      PointsOnLineD(length, spec.sampling_pitch_mm, layout.lines_closed);
  const double travelled = layout.lines_closed ? length * (n - 1) / n : length;
  e.exact = false;
  e.lines = layout.line_count_d;
  e.points = e.lines * n;
  e.scan_length_mm = e.lines * travelled;
  e.path_length_mm = e.scan_length_mm;
  if (n > 1) {
    const double h = layout.lines_closed ? length / n : length / (n - 1);
    const double leads =
        LeadPoints(spec.lead_in_mm, h) + LeadPoints(spec.lead_out_mm, h);
    e.lead_points = e.lines * leads;
    e.path_length_mm += e.lead_points * h;
  }
  // Moves: one step on a zigzag, back along the line one way.
  const double move = spec.pattern == RasterPattern::kZigzag
                          ? layout.step_pitch_mm
                          : layout.step_pitch_mm + travelled;
  e.path_length_mm += (e.lines - 1) * move;
}

}  // namespace

RasterEstimate EstimateRaster(const parts::Surface& surface,
                              const RasterSpec& spec, double speed_mm_per_s,
                              const DigitizerSettings& digitizer) {
  RequirePositive(speed_mm_per_s, "speed_mm_per_s");
  RequirePositive(digitizer.sample_rate_mhz, "sample_rate_mhz");
  RequirePositive(digitizer.record_length_us, "record_length_us");
  const RasterLayout layout = ResolveRasterUnlimited(surface, spec);
  RasterEstimate e;
  if (layout.line_count == 0) {
    EstimateCoarse(surface, spec, layout, e);
  } else {
    e.lines = static_cast<double>(layout.line_count);
    Eigen::Vector3d previous_end = Eigen::Vector3d::Zero();
    std::array<parts::LineSample, 2> ends;
    for (std::int64_t k = 0; k < layout.line_count; ++k) {
      const double fixed = layout.LineFixed(k);
      const double length = surface.LineLength(
          layout.scan_axis, fixed, layout.scan_from_mm, layout.scan_to_mm);
      const double n =
          PointsOnLineD(length, spec.sampling_pitch_mm, layout.lines_closed);
      e.points += n;
      // The travelled length: a closed loop stops one spacing before its seam.
      const double travelled =
          layout.lines_closed ? length * (n - 1) / n : length;
      e.scan_length_mm += travelled;
      e.path_length_mm += travelled;
      if (n > 1) {
        const double h = layout.lines_closed ? length / n : length / (n - 1);
        for (double lead : {spec.lead_in_mm, spec.lead_out_mm}) {
          const double c = LeadPoints(lead, h);
          e.lead_points += c;
          e.path_length_mm += c * h;
        }
      }
      // Line ends for the move from the previous line.
      double to = layout.scan_to_mm;
      if (layout.lines_closed) {
        to = layout.scan_from_mm +
             (layout.scan_to_mm - layout.scan_from_mm) * (n - 1) / n;
      }
      surface.SampleLine(layout.scan_axis, fixed, layout.scan_from_mm, to,
                         false, std::span<parts::LineSample>(ends));
      const bool reversed =
          spec.pattern == RasterPattern::kZigzag && k % 2 == 1;
      const Eigen::Vector3d& start = reversed ? ends[1].p_W : ends[0].p_W;
      const Eigen::Vector3d& end = reversed ? ends[0].p_W : ends[1].p_W;
      if (k > 0) e.path_length_mm += (start - previous_end).norm();
      previous_end = end;
    }
  }
  e.samples_per_ascan = Saturate(
      std::round(digitizer.sample_rate_mhz * digitizer.record_length_us));
  for (double* x : {&e.points, &e.lead_points, &e.lines, &e.scan_length_mm,
                    &e.path_length_mm}) {
    *x = Saturate(*x);
  }
  e.cell_time_s = Saturate(e.path_length_mm / speed_mm_per_s);
  e.ascan_bytes = Saturate(e.samples_per_ascan * 2 * e.points);
  return e;
}

void CheckEstimate(const RasterEstimate& e, const EstimateLimits& limits) {
  if (e.points > static_cast<double>(limits.max_points)) {
    throw EstimateExceedsLimits(
        "scan",
        "the scan has " + Count(e.points) + " points, more than the limit of " +
            std::to_string(limits.max_points) +
            "; use larger step or sampling pitches or a smaller region",
        e);
  }
  if (e.ascan_bytes > static_cast<double>(limits.max_ascan_bytes)) {
    throw EstimateExceedsLimits(
        "ultrasound",
        "the scan's A-scans take " + Count(e.ascan_bytes) +
            " bytes, more than the limit of " +
            std::to_string(limits.max_ascan_bytes) +
            "; shorten record_length_us, lower sample_rate_mhz or scan fewer "
            "points",
        e);
  }
}

}  // namespace utcell::planning
