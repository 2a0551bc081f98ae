#include "engine/ultrasound/transmission.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

const Material& Water() { return *FindMaterial("water"); }
const Material& Pmma() { return *FindMaterial("pmma"); }
const Material& Gfrp() { return *FindMaterial("gfrp"); }

TEST(TransmissionTest, PmmaCoefficientsMatchReference) {
  // shared/reference/ultrasound.md §4: T12 ≈ 1.36, T21 ≈ 0.635, product ≈ 0.87,
  // R ≈ 0.365, R² ≈ 0.13.
  const double zw = Water().impedance_mrayl();
  const double zp = Pmma().impedance_mrayl();
  EXPECT_NEAR(PressureTransmission(zw, zp), 1.36, 0.01);
  EXPECT_NEAR(PressureTransmission(zp, zw), 0.635, 0.005);
  const WallTransmission wt = ComputeWallTransmission(Water(), Pmma(), 2.25);
  EXPECT_NEAR(wt.product, 0.87, 0.005);
  EXPECT_NEAR(20.0 * std::log10(wt.product), -1.2, 0.06);
  EXPECT_NEAR(std::abs(wt.r_inner), 0.365, 0.005);
  EXPECT_NEAR(wt.r_inner * wt.r_inner, 0.13, 0.005);
}

TEST(TransmissionTest, EnergyConservationAtAnInterface) {
  // Intensity: R² + T² Z1/Z2 = 1; pressure continuity: 1 + R = T.
  for (double z2 : {0.4, 1.48, 3.2, 6.24, 46.0}) {
    const double z1 = 1.48;
    const double t = PressureTransmission(z1, z2);
    const double r = PressureReflection(z1, z2);
    EXPECT_NEAR(1.0 + r, t, 1e-12);
    EXPECT_NEAR(r * r + t * t * z1 / z2, 1.0, 1e-12);
  }
  EXPECT_THROW(PressureTransmission(0.0, 1.0), InvalidArgument);
  EXPECT_THROW(PressureReflection(1.0, -1.0), InvalidArgument);
}

TEST(TransmissionTest, TimeOfFlightThroughPmmaAndGfrp) {
  // 61 + 61 mm of water and 12 mm PMMA: 122/1.48 + 12/2.70 = 82.432 + 4.444 µs.
  EXPECT_NEAR(TimeOfFlightUs({61.0, 12.0, 61.0}, Water(), Pmma()),
              122.0 / 1.48 + 12.0 / 2.70, 1e-9);
  EXPECT_NEAR(TimeOfFlightUs({61.0, 12.0, 61.0}, Water(), Pmma()), 86.877,
              0.001);
  // 25 mm GFRP (the paper's cylinder wall), c = 3.2 mm/µs: 7.8125 µs inside.
  EXPECT_NEAR(TimeOfFlightUs({61.0, 25.0, 61.0}, Water(), Gfrp()),
              82.432 + 7.8125, 0.001);
  EXPECT_THROW(TimeOfFlightUs({-1.0, 12.0, 61.0}, Water(), Pmma()),
               InvalidArgument);
}

TEST(TransmissionTest, AttenuationFactor) {
  EXPECT_NEAR(AttenuationFactor(Pmma(), 10.0, 2.25),
              std::pow(10.0, -1.2 / 20.0), 1e-12);
  EXPECT_DOUBLE_EQ(AttenuationFactor(Pmma(), 0.0, 2.25), 1.0);
  EXPECT_THROW(AttenuationFactor(Pmma(), -1.0, 2.25), InvalidArgument);
}

TEST(TransmissionTest, ReverberationEchoes) {
  const WallPath path{61.0, 12.0, 61.0};
  const WallTransmission wt = ComputeWallTransmission(Water(), Pmma(), 2.25);
  std::array<Echo, 3> echoes;
  ASSERT_EQ(WallEchoes(path, Water(), Pmma(), wt, echoes), 3);
  const double attenuation = AttenuationFactor(Water(), 122.0, 2.25) *
                             AttenuationFactor(Pmma(), 12.0, 2.25);
  EXPECT_NEAR(echoes[0].amplitude, wt.product * attenuation, 1e-12);
  EXPECT_NEAR(echoes[0].time_us, TimeOfFlightUs(path, Water(), Pmma()), 1e-12);
  const double round_trip = 2.0 * 12.0 / 2.70;
  const double r2 =
      wt.r_inner * wt.r_inner * AttenuationFactor(Pmma(), 24.0, 2.25);
  for (int k = 1; k < 3; ++k) {
    EXPECT_NEAR(echoes[k].time_us - echoes[k - 1].time_us, round_trip, 1e-12);
    EXPECT_NEAR(echoes[k].amplitude / echoes[k - 1].amplitude, r2, 1e-12);
  }
  // Without wall attenuation the second pulse is R² ≈ −17.5 dB below the first.
  EXPECT_NEAR(20.0 * std::log10(wt.r_inner * wt.r_inner), -17.5, 0.2);
}

}  // namespace
}  // namespace utcell::ultrasound
