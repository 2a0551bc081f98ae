#include "engine/welds/arc_length.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/core/errors.h"
#include "engine/welds/weld_shapes.h"

namespace utcell::welds {
namespace {

// Seed 001 §3.1 example, in mm.
const BranchWeld kSeedWeld{
    .r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0, .gamma_rad = 0.0};
constexpr double kD = 30.0;  // sweep spacing d
constexpr double kN = 6.0;   // resolution N

TEST(ArcLengthTest, StepCountSurvivesBinaryRounding) {
  // The trap: the binary values' exact quotient is 4.999…, which fmod-based
  // integer division (Python's //, std::fmod) exposes even though 0.03 / 0.006
  // rounds to 5.
  EXPECT_GT(std::fmod(0.03, 0.006), 0.0059);
  EXPECT_EQ(std::floor((0.03 - std::fmod(0.03, 0.006)) / 0.006), 4.0);
  EXPECT_EQ(StepCount(0.03, 0.006), 5);
  EXPECT_EQ(StepCount(30.0, 6.0), 5);
  EXPECT_EQ(StepCount(31.0, 6.0), 5);
  EXPECT_EQ(StepCount(35.999, 6.0), 5);
  EXPECT_EQ(StepCount(0.0, 6.0), 0);
  EXPECT_THROW(StepCount(1.0, 0.0), utcell::InvalidArgument);
  EXPECT_THROW(StepCount(-1.0, 1.0), utcell::InvalidArgument);
}

TEST(ArcLengthTest, AdaptiveQuadratureIsAccurate) {
  const double pi = std::acos(-1.0);
  EXPECT_NEAR(
      IntegrateAdaptive([](double x) { return std::sin(x); }, 0, pi, 1e-12),
      2.0, 1e-12);
  // A peaked integrand forces refinement: ∫ 1/(1e-4 + x²) on [−1, 1].
  const double exact = 2.0 / 1e-2 * std::atan(1.0 / 1e-2);
  EXPECT_NEAR(IntegrateAdaptive([](double x) { return 1.0 / (1e-4 + x * x); },
                                -1, 1, 1e-12),
              exact, 1e-9 * exact);
  // Complete elliptic integral: perimeter of the ellipse a = 2, b = 1.
  const double perim = IntegrateAdaptive(
      [](double t) { return std::hypot(2 * std::sin(t), std::cos(t)); }, 0,
      2 * pi, 1e-13);
  EXPECT_NEAR(perim, 9.688448220547675, 1e-11);
}

// Achieved spacings d_i* (quadrature at 1e-10 relative, as the seed) of the
// sweep points along one full turn of the seed's branch weld.
ArcLengthErrorReport SeedSpacingReport(Reparametrization method) {
  const Curve weld = WeldCurve(kSeedWeld);
  const double pi = std::acos(-1.0);
  std::vector<double> d;
  double phi = 0.0;
  while (true) {
    const double next = AdvanceByArcLength(weld, phi, kD, kN, method);
    if (next > 2.0 * pi) break;
    d.push_back(ArcLength(weld, phi, next, 1e-10));
    phi = next;
  }
  return MakeErrorReport(d, kD);
}

TEST(ArcLengthTest, SeedBranchWeldSimplifiedSpacingError) {
  const ArcLengthErrorReport r =
      SeedSpacingReport(Reparametrization::kSimplified);
  // Seed: e_abs = 4.6 mm, e_rel = 15.3 %.
  // Measured 4.45 mm / 14.8 % (the seed's 4.6 mm / 15.3 % is 0.15 mm higher).
  EXPECT_NEAR(r.max_abs_mm, 4.5, 0.1);
  EXPECT_NEAR(r.max_rel_percent, 15.0, 0.3);
  EXPECT_GT(r.count, 60);
  // The seed's "Var(d_i*) = 4.45 mm" matches the spread max − min of d_i*, not
  // their variance (2.43 mm²); both are reported.
  EXPECT_NEAR(r.range_mm, 4.45, 0.05);
  EXPECT_NEAR(r.variance_mm2, 2.43, 0.05);
}

TEST(ArcLengthTest, SeedBranchWeldTaylorSpacingError) {
  const ArcLengthErrorReport r = SeedSpacingReport(Reparametrization::kTaylor);
  // Seed: e_abs = 0.005 mm, e_rel = 0.02 %.
  EXPECT_NEAR(r.max_abs_mm, 0.005, 0.002);
  EXPECT_NEAR(r.max_rel_percent, 0.017, 0.007);
  EXPECT_LT(r.variance_mm2, 1e-4);
  EXPECT_NEAR(r.range_mm, 0.01, 0.005);  // seed: "Var(d_i*) = 0.01 mm"
}

TEST(ArcLengthTest, SeedBranchWeldExactSpacingError) {
  const ArcLengthErrorReport r = SeedSpacingReport(Reparametrization::kExact);
  EXPECT_LT(r.max_abs_mm, 1e-6);
  EXPECT_LT(r.variance_mm2, 1e-12);
}

TEST(ArcLengthTest, ExactInversionReaches1e12Relative) {
  const Curve weld = WeldCurve(kSeedWeld);
  for (double phi0 : {0.0, 0.3, 1.2, 2.9, 4.4}) {
    for (double s : {0.5, 30.0, 250.0, -40.0}) {
      const double u =
          AdvanceByArcLength(weld, phi0, s, kN, Reparametrization::kExact);
      EXPECT_NEAR(ArcLength(weld, phi0, u, 1e-14), s,
                  1e-12 * std::abs(s) + 1e-13);
    }
  }
}

// The sweep ellipses (Eq. 27) with offset c and length L.
struct SweepErrors {
  ArcLengthErrorReport offset, length;
};
SweepErrors SeedSweepErrors(Reparametrization method, double c, double l) {
  const Curve weld = WeldCurve(kSeedWeld);
  std::vector<double> cs, ls;
  double phi = 0.0;
  for (int i = 0; i < 62; ++i) {
    const Curve e = SweepCurve(kSeedWeld, phi);
    const double psi0 = SweepStart(kSeedWeld, phi);
    const double psic = AdvanceByArcLength(e, psi0, c, kN, method);
    const double psil = AdvanceByArcLength(e, psic, l, kN, method);
    cs.push_back(ArcLength(e, psi0, psic, 1e-10));
    ls.push_back(ArcLength(e, psic, psil, 1e-10));
    phi = AdvanceByArcLength(weld, phi, kD, kN, Reparametrization::kExact);
  }
  return {MakeErrorReport(cs, c), MakeErrorReport(ls, l)};
}

TEST(ArcLengthTest, SeedSweepSegmentsOffsetAndLength) {
  const double c = 12.0, l = 60.0;
  const SweepErrors simp =
      SeedSweepErrors(Reparametrization::kSimplified, c, l);
  const SweepErrors tay = SeedSweepErrors(Reparametrization::kTaylor, c, l);
  const SweepErrors ex = SeedSweepErrors(Reparametrization::kExact, c, l);
  // Treating the ellipse as the circle of radius R2 goes wrong where b >> a.
  EXPECT_GT(simp.length.max_rel_percent, 10.0);
  EXPECT_LT(tay.length.max_rel_percent, 0.1);
  EXPECT_LT(tay.offset.max_rel_percent, 0.1);
  EXPECT_LT(ex.length.max_abs_mm, 1e-6);
  EXPECT_LT(ex.offset.max_abs_mm, 1e-6);
  EXPECT_LT(tay.length.max_abs_mm, simp.length.max_abs_mm / 100.0);
}

TEST(ArcLengthTest, UnknownMethodIsRejected) {
  EXPECT_EQ(ParseReparametrization("taylor"), Reparametrization::kTaylor);
  EXPECT_THROW(ParseReparametrization("spline"), utcell::InvalidArgument);
}

}  // namespace
}  // namespace utcell::welds
