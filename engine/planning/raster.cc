#include "engine/planning/raster.h"

#include <algorithm>
#include <cmath>
#include <span>
#include <stdexcept>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::planning {
namespace {

using parts::LineSample;
using parts::Surface;
using parts::UvBounds;

constexpr double kTol = 1e-9;
constexpr std::int64_t kMaxLines = 10'000'000;

// Checks [lo, hi] against [b_lo, b_hi] and clamps the 1e-9 tolerance away.
void CheckRange(double& lo, double& hi, double b_lo, double b_hi,
                const char* field) {
  if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
    throw InvalidArgument(
        field, std::string(field) + " = [" + FormatNumber(lo) + ", " +
                   FormatNumber(hi) + "] mm must be finite with min <= max");
  }
  if (lo < b_lo - kTol || hi > b_hi + kTol) {
    throw InvalidArgument(
        field, std::string(field) + " = [" + FormatNumber(lo) + ", " +
                   FormatNumber(hi) + "] mm leaves the surface's [" +
                   FormatNumber(b_lo) + ", " + FormatNumber(b_hi) + "] mm");
  }
  lo = std::clamp(lo, b_lo, b_hi);
  hi = std::clamp(hi, b_lo, b_hi);
}

double Spacing(double length, std::int64_t n, bool closed) {
  if (closed) return length / static_cast<double>(n);
  return n > 1 ? length / static_cast<double>(n - 1) : 0.0;
}

std::int64_t LeadPoints(double lead_mm, double spacing) {
  if (lead_mm <= 0.0 || spacing <= 0.0) return 0;
  return static_cast<std::int64_t>(std::ceil(lead_mm / spacing - kTol));
}

RasterPoint MakePoint(const Eigen::Vector3d& p, const Eigen::Vector3d& n,
                      double u, double v, std::int32_t line, bool trigger) {
  return RasterPoint{p.x(), p.y(), p.z(), n.x(), n.y(),
                     n.z(), u,     v,     line,  trigger};
}

}  // namespace

std::size_t RasterPath::scan_point_count() const {
  std::size_t n = 0;
  for (const RasterLine& l : lines) n += l.scan_points;
  return n;
}

double RasterLayout::LineFixed(std::int64_t k) const {
  if (!steps_closed && k + 1 == line_count && k > 0) return fixed_to_mm;
  return fixed_from_mm + step_pitch_mm * static_cast<double>(k);
}

std::int64_t PointsOnLine(double length_mm, double pitch_mm, bool closed) {
  const double ratio = std::floor(length_mm / pitch_mm + kTol);
  if (closed)
    return std::max<std::int64_t>(1, static_cast<std::int64_t>(ratio));
  return static_cast<std::int64_t>(ratio) + 1;
}

double PointsOnLineD(double length_mm, double pitch_mm, bool closed) {
  const double ratio = std::floor(length_mm / pitch_mm + kTol);
  return closed ? std::max(1.0, ratio) : ratio + 1.0;
}

RasterLayout ResolveRaster(const Surface& surface, const RasterSpec& spec) {
  RasterLayout layout = ResolveRasterUnlimited(surface, spec);
  if (layout.line_count == 0) {
    throw InvalidArgument(
        "step_pitch_mm",
        "step_pitch_mm = " + FormatNumber(spec.step_pitch_mm) +
            " gives more than 10^7 lines over " +
            FormatNumber(layout.fixed_to_mm - layout.fixed_from_mm) +
            " mm; use a larger step");
  }
  return layout;
}

RasterLayout ResolveRasterUnlimited(const Surface& surface,
                                    const RasterSpec& spec) {
  RequirePositive(spec.step_pitch_mm, "step_pitch_mm",
                  " must be a finite length > 0 mm");
  RequirePositive(spec.sampling_pitch_mm, "sampling_pitch_mm",
                  " must be a finite length > 0 mm");
  RequireNonNegative(spec.lead_in_mm, "lead_in_mm",
                     " must be a finite length >= 0 mm");
  RequireNonNegative(spec.lead_out_mm, "lead_out_mm",
                     " must be a finite length >= 0 mm");
  const UvBounds b = surface.bounds();
  RasterLayout layout;
  layout.scan_axis = spec.scan_axis;
  UvRegion r = spec.region_mm.value_or(
      UvRegion{b.u_min_mm, b.u_max_mm, b.v_min_mm, b.v_max_mm});
  CheckRange(r.u_min_mm, r.u_max_mm, b.u_min_mm, b.u_max_mm, "region_mm.u");
  CheckRange(r.v_min_mm, r.v_max_mm, b.v_min_mm, b.v_max_mm, "region_mm.v");
  layout.region_mm = r;
  const bool v_all_round = b.v_periodic && r.v_max_mm - r.v_min_mm >=
                                               (b.v_max_mm - b.v_min_mm) - kTol;
  const bool along_u = spec.scan_axis == ScanAxis::kU;
  layout.fixed_from_mm = along_u ? r.v_min_mm : r.u_min_mm;
  layout.fixed_to_mm = along_u ? r.v_max_mm : r.u_max_mm;
  layout.scan_from_mm = along_u ? r.u_min_mm : r.v_min_mm;
  layout.scan_to_mm = along_u ? r.u_max_mm : r.v_max_mm;
  layout.steps_closed = along_u && v_all_round;
  layout.lines_closed = !along_u && v_all_round;
  const double extent = layout.fixed_to_mm - layout.fixed_from_mm;
  layout.line_count_d =
      PointsOnLineD(extent, spec.step_pitch_mm, layout.steps_closed);
  // Checked in doubles first: the integer count would overflow.
  if (extent / spec.step_pitch_mm > static_cast<double>(kMaxLines)) {
    layout.step_pitch_mm = spec.step_pitch_mm;
    return layout;
  }
  layout.line_count =
      PointsOnLine(extent, spec.step_pitch_mm, layout.steps_closed);
  layout.step_pitch_mm =
      Spacing(extent, layout.line_count, layout.steps_closed);
  return layout;
}

namespace {

// Line k's points, appended to *out in travel order: its samples (into
// `buffer`, one line long), with the lead points straight along its end
// tangents.
void AppendLinePoints(const Surface& surface, const RasterLayout& layout,
                      const RasterSpec& spec, const RasterLine& line,
                      std::int64_t k, std::vector<LineSample>& buffer,
                      std::vector<RasterPoint>* out) {
  if (buffer.size() < line.scan_points) buffer.resize(line.scan_points);
  const std::span<LineSample> samples(buffer.data(), line.scan_points);
  surface.SampleLine(layout.scan_axis, line.fixed_mm, layout.scan_from_mm,
                     layout.scan_to_mm, layout.lines_closed, samples);
  const bool along_u = layout.scan_axis == ScanAxis::kU;
  const auto at = [&](std::size_t i) -> const LineSample& {
    return samples[line.reversed ? samples.size() - 1 - i : i];
  };
  const auto id = static_cast<std::int32_t>(k);
  const double h = line.sampling_pitch_mm;
  const double sign = line.reversed ? -1.0 : 1.0;  // travel in scan parameter
  const auto lead = [&](const LineSample& end, const LineSample& inner,
                        std::int64_t count, double direction) {
    // direction -1: before `end` (lead-in), +1: after it (lead-out).
    const Eigen::Vector3d t = (end.p_W - inner.p_W).normalized();
    for (std::int64_t j = 0; j < count; ++j) {
      const double d = direction < 0 ? h * static_cast<double>(count - j)
                                     : h * static_cast<double>(j + 1);
      const double ds = -direction * sign * d;  // parameter offset (approx.)
      const Eigen::Vector3d p = end.p_W + d * t;
      out->push_back(MakePoint(p, end.n_W, end.u_mm + (along_u ? -ds : 0.0),
                               end.v_mm + (along_u ? 0.0 : -ds), id, false));
    }
  };
  const std::size_t n = samples.size();
  if (n > 1) lead(at(0), at(1), LeadPoints(spec.lead_in_mm, h), -1.0);
  for (std::size_t i = 0; i < n; ++i) {
    const LineSample& s = at(i);
    out->push_back(MakePoint(s.p_W, s.n_W, s.u_mm, s.v_mm, id, true));
  }
  if (n > 1) lead(at(n - 1), at(n - 2), LeadPoints(spec.lead_out_mm, h), 1.0);
}

}  // namespace

RasterPath PlanRasterLines(const Surface& surface, const RasterSpec& spec,
                           std::int64_t max_points) {
  const RasterLayout layout = ResolveRaster(surface, spec);
  RasterPath path;
  path.scan_axis = layout.scan_axis;
  path.region_mm = layout.region_mm;
  path.step_pitch_mm = layout.step_pitch_mm;
  path.lines.resize(static_cast<std::size_t>(layout.line_count));
  std::int64_t total = 0;
  for (std::int64_t k = 0; k < layout.line_count; ++k) {
    RasterLine& line = path.lines[static_cast<std::size_t>(k)];
    line.fixed_mm = layout.LineFixed(k);
    line.length_mm = surface.LineLength(layout.scan_axis, line.fixed_mm,
                                        layout.scan_from_mm, layout.scan_to_mm);
    if (line.length_mm / spec.sampling_pitch_mm >
        static_cast<double>(max_points)) {
      throw InvalidArgument(
          "sampling_pitch_mm",
          "sampling_pitch_mm = " + FormatNumber(spec.sampling_pitch_mm) +
              " gives more than the limit of " + std::to_string(max_points) +
              " points");
    }
    const std::int64_t n = PointsOnLine(line.length_mm, spec.sampling_pitch_mm,
                                        layout.lines_closed);
    line.scan_points = static_cast<std::size_t>(n);
    line.sampling_pitch_mm = Spacing(line.length_mm, n, layout.lines_closed);
    line.reversed = spec.pattern == RasterPattern::kZigzag && (k % 2 == 1);
    const std::int64_t leads =
        n > 1 ? LeadPoints(spec.lead_in_mm, line.sampling_pitch_mm) +
                    LeadPoints(spec.lead_out_mm, line.sampling_pitch_mm)
              : 0;
    line.count = static_cast<std::size_t>(n + leads);
    line.first = static_cast<std::size_t>(total);
    total += n + leads;
    if (total > max_points) {
      throw InvalidArgument(
          "sampling_pitch_mm",
          "the raster has more than the limit of " +
              std::to_string(max_points) +
              " points; use larger pitches or a smaller region");
    }
  }
  return path;
}

RasterPath PlanRaster(const Surface& surface, const RasterSpec& spec,
                      std::int64_t max_points) {
  RasterPath path = PlanRasterLines(surface, spec, max_points);
  const RasterLayout layout = ResolveRaster(surface, spec);
  std::size_t total = 0;
  for (const RasterLine& line : path.lines) total += line.count;
  // One allocation for the points, one line's buffer for the samples.
  path.points.reserve(total);
  std::vector<LineSample> buffer;
  for (std::size_t k = 0; k < path.lines.size(); ++k)
    AppendLinePoints(surface, layout, spec, path.lines[k],
                     static_cast<std::int64_t>(k), buffer, &path.points);
  return path;
}

RasterPointReader::RasterPointReader(const Surface& surface,
                                     const RasterSpec& spec,
                                     const RasterPath& lines)
    : surface_(surface),
      spec_(spec),
      layout_(ResolveRaster(surface, spec)),
      lines_(lines.lines) {
  for (const RasterLine& line : lines_) size_ += line.count;
}

const RasterPoint& RasterPointReader::operator[](std::size_t i) {
  if (i >= size_)
    throw std::out_of_range("RasterPointReader: point " + std::to_string(i) +
                            " of " + std::to_string(size_));
  for (int j = 0; j < 2; ++j) {
    const Held& h = held_[j];
    if (h.line < 0) continue;
    const RasterLine& line = lines_[static_cast<std::size_t>(h.line)];
    if (i >= line.first && i < line.first + line.count) {
      next_ = 1 - j;  // the other slot is now the one used less recently
      return h.points[i - line.first];
    }
  }
  // The line of point i, sampled into the slot not used last.
  const auto it = std::upper_bound(
      lines_.begin(), lines_.end(), i,
      [](std::size_t x, const RasterLine& line) { return x < line.first; });
  const auto k = static_cast<std::int64_t>(it - lines_.begin()) - 1;
  Held& h = held_[next_];
  next_ = 1 - next_;
  h.line = -1;
  h.points.clear();
  AppendLinePoints(surface_, layout_, spec_,
                   lines_[static_cast<std::size_t>(k)], k, samples_, &h.points);
  h.line = k;
  return h.points[i - lines_[static_cast<std::size_t>(k)].first];
}

}  // namespace utcell::planning
