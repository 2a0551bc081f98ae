#pragma once

// Arc length of parametrised curves and the three re-parametrisation methods of
// seed 001 §3.1: simplified (Δu = S / r_nominal), the second-order Taylor step
// (Eq. 25) and an exact inversion (adaptive Gauss–Kronrod quadrature +
// safeguarded Newton).

#include <Eigen/Core>
#include <functional>
#include <span>
#include <string_view>

namespace utcell::welds {

/// A point of a parametrised curve u ↦ p(u) in mm, with dp/du and d²p/du², and
/// the inward unit normal of the inspected surface there (the wanted beam
/// direction).
struct CurvePoint {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d dp = Eigen::Vector3d::Zero();
  Eigen::Vector3d ddp = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

/// A curve as a callable; `nominal_radius_mm` is what the simplified method
/// divides by (the seed's circle of radius R1 for the branch weld).
struct Curve {
  std::function<CurvePoint(double)> eval;
  double nominal_radius_mm = 1.0;
};

enum class Reparametrization { kSimplified, kTaylor, kExact };

/// "simplified" | "taylor" | "exact" → the method; throws
/// utcell::InvalidArgument.
Reparametrization ParseReparametrization(std::string_view name);
std::string_view ToString(Reparametrization method);

/// ∫_a^b f(u) du by adaptive 7/15-point Gauss–Kronrod to |error| ≲ rel_tol·|I|
/// (depth-limited at 40 bisections). Never throws.
double IntegrateAdaptive(const std::function<double(double)>& f, double a,
                         double b, double rel_tol);

/// Arc length of the curve from u = a to u = b (negative when b < a), mm.
double ArcLength(const Curve& curve, double a, double b,
                 double rel_tol = 1e-12);

/// Number of steps n = [S/N] of Eq. 25, robust to S/N landing a hair below an
/// integer in binary (the binary values' exact quotient 0.03/0.006 is 4.999…,
/// so fmod-based integer division gives 4): a ratio within 1e-9 relative of an
/// integer counts as that integer. Throws utcell::InvalidArgument when N <= 0
/// or S < 0.
long StepCount(double s_mm, double n_mm);

/// The parameter u with arc length S from u_start, by `method` at resolution N
/// (resolution matters for kTaylor only: n = [S/N] steps of Eq. 25, then one
/// last step of the remainder S − n·N, which the seed drops; with S a multiple
/// of N the result is the seed's). kExact inverts to 1e-12 relative. S may be
/// negative (walk backwards). Throws utcell::InvalidArgument for N <= 0.
double AdvanceByArcLength(const Curve& curve, double u_start, double s_mm,
                          double resolution_mm, Reparametrization method);

/// One step of Eq. 25 from u by arc length h (mm).
double TaylorStep(const Curve& curve, double u, double h_mm);

/// The seed's error figures for achieved lengths against a nominal one:
/// e_abs = max |d_i* − d|, e_rel = 100·e_abs/d, and the (population) variance
/// of d_i*.
struct ArcLengthErrorReport {
  double max_abs_mm = 0.0;
  double max_rel_percent = 0.0;
  double variance_mm2 = 0.0;
  double mean_mm = 0.0;
  /// max d_i* − min d_i*: what the seed's "Var(d_i*)" figures (4.45 mm, 0.01
  /// mm) match.
  double range_mm = 0.0;
  int count = 0;
};
ArcLengthErrorReport MakeErrorReport(std::span<const double> achieved_mm,
                                     double nominal_mm);

}  // namespace utcell::welds
