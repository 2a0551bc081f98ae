#include "engine/welds/arc_length.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

// Gauss–Kronrod 7/15 nodes and weights on [−1, 1].
constexpr double kXgk[8] = {
    0.991455371120812639206854697526329, 0.949107912342758524526189684047851,
    0.864864423359769072789712788640926, 0.741531185599394439863864773280788,
    0.586087235467691130294144845693013, 0.405845151377397166906606412076961,
    0.207784955007898467600689403773245, 0.000000000000000000000000000000000};
constexpr double kWgk[8] = {
    0.022935322010529224963732008058970, 0.063092092629978553290700663189204,
    0.104790010322250183839876322541518, 0.140653259715525918745189590510238,
    0.169004726639267902826583426598550, 0.190350578064785409913256402421014,
    0.204432940075298892414161999234649, 0.209482141084727828012999174891714};
constexpr double kWg[4] = {
    0.129484966168869693270611432679082, 0.279705391489276667901467771423780,
    0.381830050505118944950369775488975, 0.417959183673469387755102040816327};

struct GkResult {
  double kronrod;
  double error;
};

GkResult Gk15(const std::function<double(double)>& f, double a, double b) {
  const double c = 0.5 * (a + b), h = 0.5 * (b - a);
  const double fc = f(c);
  double k = fc * kWgk[7];
  double g = fc * kWg[3];
  for (int j = 0; j < 7; ++j) {
    const double f1 = f(c - h * kXgk[j]), f2 = f(c + h * kXgk[j]);
    k += kWgk[j] * (f1 + f2);
    if (j % 2 == 1) g += kWg[j / 2] * (f1 + f2);
  }
  return {k * h, std::abs((k - g) * h)};
}

double Adapt(const std::function<double(double)>& f, double a, double b,
             const GkResult& whole, double abs_tol, int depth) {
  if (whole.error <= abs_tol || depth >= 40) return whole.kronrod;
  const double m = 0.5 * (a + b);
  const GkResult left = Gk15(f, a, m), right = Gk15(f, m, b);
  // Converged when refinement no longer changes the sum beyond the tolerance.
  if (std::abs(left.kronrod + right.kronrod - whole.kronrod) <= 1e-3 * abs_tol)
    return left.kronrod + right.kronrod;
  return Adapt(f, a, m, left, 0.5 * abs_tol, depth + 1) +
         Adapt(f, m, b, right, 0.5 * abs_tol, depth + 1);
}

double Speed(const Curve& curve, double u) { return curve.eval(u).dp.norm(); }

}  // namespace

Reparametrization ParseReparametrization(std::string_view name) {
  if (name == "simplified") return Reparametrization::kSimplified;
  if (name == "taylor") return Reparametrization::kTaylor;
  if (name == "exact") return Reparametrization::kExact;
  throw utcell::InvalidArgument(
      "reparametrization", "unknown reparametrization \"" + std::string(name) +
                               "\"; use exact, taylor or simplified");
}

std::string_view ToString(Reparametrization method) {
  switch (method) {
    case Reparametrization::kSimplified:
      return "simplified";
    case Reparametrization::kTaylor:
      return "taylor";
    case Reparametrization::kExact:
      return "exact";
  }
  return "exact";
}

double IntegrateAdaptive(const std::function<double(double)>& f, double a,
                         double b, double rel_tol) {
  if (a == b) return 0.0;
  const GkResult whole = Gk15(f, a, b);
  const double scale =
      std::abs(whole.kronrod) > 0.0 ? std::abs(whole.kronrod) : 1.0;
  return Adapt(f, a, b, whole, rel_tol * scale, 0);
}

double ArcLength(const Curve& curve, double a, double b, double rel_tol) {
  return IntegrateAdaptive([&](double u) { return Speed(curve, u); }, a, b,
                           rel_tol);
}

long StepCount(double s_mm, double n_mm) {
  if (!(n_mm > 0.0)) {
    std::ostringstream os;
    os << "resolution " << n_mm << " mm must be positive";
    throw utcell::InvalidArgument("resolution_mm", os.str());
  }
  if (!(s_mm >= 0.0)) {
    std::ostringstream os;
    os << "arc length " << s_mm << " mm must be non-negative";
    throw utcell::InvalidArgument("arc_length_mm", os.str());
  }
  const double ratio = s_mm / n_mm;
  const double nearest = std::round(ratio);
  if (std::abs(ratio - nearest) <= 1e-9 * std::max(1.0, ratio))
    return static_cast<long>(nearest);
  return static_cast<long>(std::floor(ratio));
}

double TaylorStep(const Curve& curve, double u, double h_mm) {
  const CurvePoint c = curve.eval(u);
  const double g = c.dp.norm();
  const double dd = c.dp.dot(c.ddp);
  return u + (h_mm - dd / (2.0 * g * g * g) * h_mm * h_mm) / g;
}

double AdvanceByArcLength(const Curve& curve, double u_start, double s_mm,
                          double resolution_mm, Reparametrization method) {
  if (!(resolution_mm > 0.0)) {
    std::ostringstream os;
    os << "resolution " << resolution_mm << " mm must be positive";
    throw utcell::InvalidArgument("resolution_mm", os.str());
  }
  if (s_mm == 0.0) return u_start;
  switch (method) {
    case Reparametrization::kSimplified:
      return u_start + s_mm / curve.nominal_radius_mm;
    case Reparametrization::kTaylor: {
      const double sign = s_mm < 0.0 ? -1.0 : 1.0;
      const double s = std::abs(s_mm);
      const long n = StepCount(s, resolution_mm);
      double u = u_start;
      for (long k = 0; k < n; ++k)
        u = TaylorStep(curve, u, sign * resolution_mm);
      const double rest = s - static_cast<double>(n) * resolution_mm;
      if (rest > 1e-9 * resolution_mm) u = TaylorStep(curve, u, sign * rest);
      return u;
    }
    case Reparametrization::kExact:
      break;
  }
  // Newton on F(u) = ∫_{u_start}^{u} |p'| − S, F' = |p'| > 0, kept inside a
  // bracket that always contains the root; F is accumulated piecewise to keep
  // each quadrature short.
  const double target = s_mm;
  double u = u_start + s_mm / Speed(curve, u_start);
  double f_at_u = ArcLength(curve, u_start, u, 1e-14) - target;
  double lo = u_start, hi = u;
  double f_lo = -target, f_hi = f_at_u;
  // Widen until the bracket straddles the root (F is monotone in u).
  double step = u - u_start;
  int guard = 0;
  while (f_lo * f_hi > 0.0 && guard++ < 60) {
    lo = hi;
    f_lo = f_hi;
    step *= 2.0;
    hi = lo + step;
    f_hi = f_lo + ArcLength(curve, lo, hi, 1e-14);
    u = hi;
    f_at_u = f_hi;
  }
  for (int it = 0; it < 100; ++it) {
    if (std::abs(f_at_u) <= 1e-13 * std::abs(target)) break;
    double next = u - f_at_u / Speed(curve, u);
    const double a = std::min(lo, hi), b = std::max(lo, hi);
    if (!(next > a && next < b)) next = 0.5 * (lo + hi);
    const double f_next = f_at_u + ArcLength(curve, u, next, 1e-14);
    if ((f_next < 0.0) == (f_lo < 0.0)) {
      lo = next;
      f_lo = f_next;
    } else {
      hi = next;
      f_hi = f_next;
    }
    const bool stalled = std::abs(next - u) <= 1e-16 * (1.0 + std::abs(u));
    u = next;
    f_at_u = f_next;
    if (stalled) break;
  }
  return u;
}

ArcLengthErrorReport MakeErrorReport(std::span<const double> achieved_mm,
                                     double nominal_mm) {
  ArcLengthErrorReport r;
  r.count = static_cast<int>(achieved_mm.size());
  if (achieved_mm.empty()) return r;
  double sum = 0.0;
  double lo = achieved_mm[0], hi = achieved_mm[0];
  for (double d : achieved_mm) {
    lo = std::min(lo, d);
    hi = std::max(hi, d);
    r.max_abs_mm = std::max(r.max_abs_mm, std::abs(d - nominal_mm));
    sum += d;
  }
  r.range_mm = hi - lo;
  r.mean_mm = sum / static_cast<double>(achieved_mm.size());
  double var = 0.0;
  for (double d : achieved_mm) var += (d - r.mean_mm) * (d - r.mean_mm);
  r.variance_mm2 = var / static_cast<double>(achieved_mm.size());
  r.max_rel_percent =
      nominal_mm != 0.0 ? 100.0 * r.max_abs_mm / nominal_mm : 0.0;
  return r;
}

}  // namespace utcell::welds
