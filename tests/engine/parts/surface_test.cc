#include "engine/parts/surface.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/core/errors.h"

namespace utcell::parts {
namespace {

using Eigen::Vector3d;

// A parabolic sheet z = x²/(2a) with u = x²/2 (not arc length): exercises the
// default numeric integration of Surface::LineLength/SampleLine.
class ParabolicSheet : public Surface {
 public:
  const std::string& name() const override { return name_; }
  UvBounds bounds() const override { return {0.5, 1000, 0, 50, false}; }
  double wall_thickness_mm() const override { return 5; }
  SurfacePoint Evaluate(double u, double v) const override {
    CheckInBounds(bounds(), u, v);
    const double x = std::sqrt(2.0 * u);
    const double dxdu = 1.0 / x;
    SurfacePoint sp;
    sp.p_W = Vector3d(x, v, x * x / (2 * kA));
    sp.du_W = Vector3d(1, 0, x / kA) * dxdu;
    sp.dv_W = Vector3d::UnitY();
    sp.n_W = Vector3d(-x / kA, 0, 1).normalized();
    return sp;
  }
  SurfaceProjection Project(const Vector3d&) const override { return {}; }
  WallCrossing CrossWall(double, double) const override { return {}; }
  // Exact arc length from x = 0 to x of z = x²/(2a).
  static double Arc(double x) {
    const double t = x / kA;
    return 0.5 * kA * (t * std::sqrt(1 + t * t) + std::asinh(t));
  }
  static constexpr double kA = 10.0;

 private:
  std::string name_ = "parabola";
};

TEST(Surface, NumericLineLengthMatchesTheClosedForm) {
  ParabolicSheet s;
  // u from 2 to 50 is x from 2 to 10.
  EXPECT_NEAR(s.LineLength(ScanAxis::kU, 0, 2, 50),
              ParabolicSheet::Arc(10) - ParabolicSheet::Arc(2), 1e-9);
  EXPECT_NEAR(s.LineLength(ScanAxis::kV, 8, 0, 50), 50.0, 1e-9);
}

TEST(Surface, NumericSamplingIsEquallySpacedByArcLength) {
  ParabolicSheet s;
  std::vector<LineSample> out(41);
  s.SampleLine(ScanAxis::kU, 3, 2, 50, false, out);
  const double total = ParabolicSheet::Arc(10) - ParabolicSheet::Arc(2);
  EXPECT_NEAR(out.front().p_W.x(), 2.0, 1e-12);
  EXPECT_NEAR(out.back().p_W.x(), 10.0, 1e-12);
  for (std::size_t k = 0; k < out.size(); ++k) {
    const double s_k =
        ParabolicSheet::Arc(out[k].p_W.x()) - ParabolicSheet::Arc(2);
    EXPECT_NEAR(s_k, total * k / 40.0, 1e-9) << k;
    EXPECT_DOUBLE_EQ(out[k].v_mm, 3.0);
  }
}

TEST(Surface, WrapAndBounds) {
  const UvBounds b{0, 10, 0, 100, true};
  EXPECT_DOUBLE_EQ(WrapV(b, 130), 30);
  EXPECT_DOUBLE_EQ(WrapV(b, -30), 70);
  EXPECT_DOUBLE_EQ(WrapV(b, 100), 0);
  EXPECT_NO_THROW(CheckInBounds(b, 10 + 1e-10, 500));
  EXPECT_THROW(CheckInBounds(b, 10.1, 5), InvalidArgument);
  EXPECT_THROW(CheckInBounds(b, 5, NAN), InvalidArgument);
  const UvBounds flat{0, 10, 0, 100, false};
  EXPECT_THROW(CheckInBounds(flat, 5, 100.01), InvalidArgument);
}

}  // namespace
}  // namespace utcell::parts
