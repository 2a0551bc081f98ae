#include "engine/ultrasound/shadow.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

const Probe kPaperProbe{2.25, 12.7};
const Material& Water() { return *FindMaterial("water"); }
double Db(std::complex<double> factor) {
  return 20.0 * std::log10(std::abs(factor));
}

// Both probes 61 mm from the defect plane (the paper's water path on both
// sides).
ShadowKernel PaperKernel() {
  const MgbBeam beam(kPaperProbe, Water());
  return ShadowKernel(beam, beam.Plane(61.0), beam.Plane(61.0), 61.0);
}

BeamDefect Disc(double diameter, double cx = 0.0, double cy = 0.0) {
  BeamDefect d;
  d.shape = BeamDefect::Shape::kDisc;
  d.z_mm = 61.0;
  d.diameter_mm = diameter;
  d.center_x_mm = cx;
  d.center_y_mm = cy;
  return d;
}

BeamDefect Polygon(std::vector<double> xy) {
  BeamDefect d;
  d.shape = BeamDefect::Shape::kPolygon;
  d.z_mm = 61.0;
  d.vertices_xy_mm = std::move(xy);
  return d;
}

TEST(ShadowTest, GridHoldsTheWholeWeight) {
  const ShadowKernel k = PaperKernel();
  EXPECT_LT(std::abs(k.grid_weight() - k.total_weight()),
            1e-3 * std::abs(k.total_weight()));
  EXPECT_GT(k.cells_per_side(), 100);
}

TEST(ShadowTest, StraightEdgeOnAxisBlocksHalf) {
  const ShadowKernel k = PaperKernel();
  // Half-planes x > 0, x < 0, y > 0 and a tilted one through the axis, as big
  // polygons.
  const double L = 500.0;
  for (const auto& xy :
       std::vector<std::vector<double>>{{0, -L, L, -L, L, L, 0, L},
                                        {-L, -L, 0, -L, 0, L, -L, L},
                                        {-L, 0, L, 0, L, L, -L, L},
                                        {-L, -L, L, L, -L, L}}) {
    const auto f = k.ShadowFactor(Polygon(xy));
    EXPECT_NEAR(std::abs(f), 0.5, 2e-3);
    EXPECT_NEAR(Db(f), -6.02, 0.03);
  }
}

TEST(ShadowTest, CentredDiscsMatchReferenceFigures) {
  // Reference §6: 2, 4, 6, 10 mm fully blocking discs at 61 mm → about −1.0,
  // −3.2, −5.6, −12.9 dB. The reference rounds to 0.1 dB and the MGB field is
  // itself within ~0.2 % of exact here, so we allow 0.1 dB (we get −0.97,
  // −3.14, −5.56, −12.85).
  const ShadowKernel k = PaperKernel();
  const double diameters[] = {2.0, 4.0, 6.0, 10.0};
  const double expected_db[] = {-1.0, -3.2, -5.6, -12.9};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(Db(k.ShadowFactor(Disc(diameters[i]))), expected_db[i], 0.1)
        << diameters[i];
  }
}

TEST(ShadowTest, DiscAndEquivalentPolygonAgree) {
  const ShadowKernel k = PaperKernel();
  std::vector<double> xy;
  const int n = 64;
  // Polygon with the disc's area: circumradius r·sqrt(2π/(n sin(2π/n))).
  const double r = 2.0 * std::sqrt(2.0 * M_PI / (n * std::sin(2.0 * M_PI / n)));
  for (int i = 0; i < n; ++i) {
    xy.push_back(1.0 + r * std::cos(2.0 * M_PI * i / n));
    xy.push_back(0.5 + r * std::sin(2.0 * M_PI * i / n));
  }
  EXPECT_NEAR(std::abs(k.ShadowFactor(Polygon(xy))),
              std::abs(k.ShadowFactor(Disc(4.0, 1.0, 0.5))), 2e-3);
}

TEST(ShadowTest, GrowsMonotonicallyWithSize) {
  const ShadowKernel k = PaperKernel();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    const double cx = u(rng), cy = u(rng);
    double previous = 1.0 + 1e-12;
    for (double d = 0.25; d <= 16.0; d += 0.25) {
      const double a = std::abs(k.ShadowFactor(Disc(d, cx, cy)));
      EXPECT_LT(a, previous) << "d=" << d << " c=" << cx << "," << cy;
      previous = a;
    }
  }
}

TEST(ShadowTest, VanishesOutsideTheBeam) {
  const ShadowKernel k = PaperKernel();
  // Far outside the grid: exactly 1 (bounding-circle test).
  EXPECT_EQ(k.ShadowFactor(Disc(4.0, 200.0, 0.0)), std::complex<double>(1.0));
  // At 15 mm off axis the beam weight is negligible.
  EXPECT_NEAR(std::abs(k.ShadowFactor(Disc(4.0, 15.0, 0.0))), 1.0, 1e-3);
  // Shadow fades as the defect moves out of the beam.
  EXPECT_LT(std::abs(k.ShadowFactor(Disc(4.0, 0.0, 0.0))),
            std::abs(k.ShadowFactor(Disc(4.0, 3.0, 0.0))));
}

TEST(ShadowTest, PartialTransmission) {
  const ShadowKernel k = PaperKernel();
  BeamDefect d = Disc(6.0);
  const auto blocked = k.ShadowFactor(d);
  d.transmission = 1.0;
  EXPECT_NEAR(std::abs(k.ShadowFactor(d) - 1.0), 0.0, 1e-12);
  d.transmission = 0.5;
  EXPECT_NEAR(std::abs(k.ShadowFactor(d) - 0.5 * (1.0 + blocked)), 0.0, 1e-12);
}

TEST(ShadowTest, ProductIntegralMatchesGridForDifferentDistances) {
  const MgbBeam beam(kPaperProbe, Water());
  const ShadowKernel k(beam, beam.Plane(40.0), beam.Plane(90.0), 40.0);
  EXPECT_LT(std::abs(k.grid_weight() / k.total_weight() - 1.0), 1e-3);
  // Reciprocity: ∫ p_T p_R over a plane between the probes does not depend on
  // the plane's position.
  const auto a = ProductIntegral(beam.Plane(40.0), beam.Plane(90.0));
  const auto b = ProductIntegral(beam.Plane(65.0), beam.Plane(65.0));
  EXPECT_NEAR(std::abs(a), std::abs(b), 1e-3 * std::abs(b));
}

TEST(ShadowTest, Validation) {
  EXPECT_NO_THROW(ValidateBeamDefect(Disc(2.0)));
  EXPECT_THROW(ValidateBeamDefect(Disc(0.0)), InvalidArgument);
  BeamDefect d = Disc(2.0);
  d.transmission = 1.5;
  EXPECT_THROW(ValidateBeamDefect(d), InvalidArgument);
  EXPECT_THROW(ValidateBeamDefect(Polygon({0, 0, 1, 1})), InvalidArgument);
  EXPECT_THROW(ValidateBeamDefect(Polygon({0, 0, 1, 1, 2})), InvalidArgument);
  EXPECT_NO_THROW(ValidateBeamDefect(Polygon({0, 0, 1, 0, 0, 1})));
  d = Disc(2.0);
  d.z_mm = -1.0;
  EXPECT_THROW(ValidateBeamDefect(d), InvalidArgument);
}

}  // namespace
}  // namespace utcell::ultrasound
