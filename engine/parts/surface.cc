#include "engine/parts/surface.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::parts {
namespace {

constexpr int kSegments = 256;
constexpr double kTol = 1e-9;

// Speed |dp/ds| of the line along `axis` at parameter s.
double Speed(const Surface& s, ScanAxis axis, double fixed, double t) {
  const SurfacePoint sp =
      axis == ScanAxis::kU ? s.Evaluate(t, fixed) : s.Evaluate(fixed, t);
  return (axis == ScanAxis::kU ? sp.du_W : sp.dv_W).norm();
}

// Arc length of [a, b] by 5-point Gauss-Legendre (exact for a degree-9 speed).
double GaussLength(const Surface& s, ScanAxis axis, double fixed, double a,
                   double b) {
  static constexpr double kX[] = {0.0, 0.5384693101056831, 0.9061798459386640};
  static constexpr double kW[] = {0.5688888888888889, 0.4786286704993665,
                                  0.2369268850561891};
  const double mid = 0.5 * (a + b);
  const double half = 0.5 * (b - a);
  double sum = kW[0] * Speed(s, axis, fixed, mid);
  for (int i = 1; i < 3; ++i) {
    sum += kW[i] * (Speed(s, axis, fixed, mid - half * kX[i]) +
                    Speed(s, axis, fixed, mid + half * kX[i]));
  }
  return half * sum;
}

// Cumulative arc length at kSegments + 1 equally spaced parameters.
std::array<double, kSegments + 1> LengthTable(const Surface& s, ScanAxis axis,
                                              double fixed, double from,
                                              double to) {
  std::array<double, kSegments + 1> table{};
  const double h = (to - from) / kSegments;
  for (int i = 0; i < kSegments; ++i) {
    table[i + 1] = table[i] + GaussLength(s, axis, fixed, from + i * h,
                                          from + (i + 1) * h);
  }
  return table;
}

LineSample MakeSample(const Surface& s, ScanAxis axis, double fixed, double t) {
  const double u = axis == ScanAxis::kU ? t : fixed;
  const double v = axis == ScanAxis::kU ? fixed : t;
  const SurfacePoint sp = s.Evaluate(u, v);
  return LineSample{u, v, sp.p_W, sp.n_W};
}

}  // namespace

double WrapV(const UvBounds& b, double v_mm) {
  if (!b.v_periodic) return v_mm;
  const double period = b.v_max_mm - b.v_min_mm;
  double w = std::fmod(v_mm - b.v_min_mm, period);
  if (w < 0) w += period;
  if (w >= period) w = 0.0;
  return b.v_min_mm + w;
}

void CheckInBounds(const UvBounds& b, double u_mm, double v_mm) {
  if (!(u_mm >= b.u_min_mm - kTol && u_mm <= b.u_max_mm + kTol)) {
    throw InvalidArgument("u_mm", "u = " + FormatNumber(u_mm) +
                                      " mm lies outside the surface's [" +
                                      FormatNumber(b.u_min_mm) + ", " +
                                      FormatNumber(b.u_max_mm) + "] mm");
  }
  if (!std::isfinite(v_mm) || (!b.v_periodic && !(v_mm >= b.v_min_mm - kTol &&
                                                  v_mm <= b.v_max_mm + kTol))) {
    throw InvalidArgument("v_mm", "v = " + FormatNumber(v_mm) +
                                      " mm lies outside the surface's [" +
                                      FormatNumber(b.v_min_mm) + ", " +
                                      FormatNumber(b.v_max_mm) + "] mm");
  }
}

double Surface::LineLength(ScanAxis axis, double fixed_mm, double from_mm,
                           double to_mm) const {
  if (to_mm <= from_mm) return 0.0;
  return LengthTable(*this, axis, fixed_mm, from_mm, to_mm)[kSegments];
}

void Surface::SampleLine(ScanAxis axis, double fixed_mm, double from_mm,
                         double to_mm, bool closed,
                         std::span<LineSample> out) const {
  if (out.empty()) return;
  if (to_mm <= from_mm || out.size() == 1) {
    for (LineSample& s : out) s = MakeSample(*this, axis, fixed_mm, from_mm);
    return;
  }
  const auto table = LengthTable(*this, axis, fixed_mm, from_mm, to_mm);
  const double total = table[kSegments];
  const double h = (to_mm - from_mm) / kSegments;
  const double n = static_cast<double>(closed ? out.size() : out.size() - 1);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double target = total * static_cast<double>(k) / n;
    // The segment holding the target, then Newton on the parameter within it
    // (speed > 0 on a regular chart, so the length is strictly increasing).
    const auto it = std::upper_bound(table.begin(), table.end(), target);
    const int seg =
        std::clamp(static_cast<int>(it - table.begin()) - 1, 0, kSegments - 1);
    const double a = from_mm + seg * h;
    double t = a + h * (target - table[seg]) /
                       std::max(table[seg + 1] - table[seg], 1e-300);
    for (int iter = 0; iter < 8; ++iter) {
      const double err =
          table[seg] + GaussLength(*this, axis, fixed_mm, a, t) - target;
      const double speed = Speed(*this, axis, fixed_mm, t);
      if (speed <= 0.0) break;
      const double dt = err / speed;
      t = std::clamp(t - dt, a, a + h);
      if (std::abs(dt) < 1e-12) break;
    }
    if (!closed && k + 1 == out.size()) t = to_mm;
    out[k] = MakeSample(*this, axis, fixed_mm, t);
  }
}

void Surface::IsometricSampleLine(ScanAxis axis, double fixed_mm,
                                  double from_mm, double to_mm, bool closed,
                                  std::span<LineSample> out) const {
  if (out.empty()) return;
  const double n = static_cast<double>(closed ? out.size() : out.size() - 1);
  const double step = n > 0 ? (to_mm - from_mm) / n : 0.0;
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double t = (!closed && k + 1 == out.size() && k > 0)
                         ? to_mm
                         : from_mm + step * static_cast<double>(k);
    out[k] = MakeSample(*this, axis, fixed_mm, t);
  }
}

}  // namespace utcell::parts
