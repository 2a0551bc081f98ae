#include "engine/ultrasound/angle_beam.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

Solid Steel() { return Solid{}; }  // 5920 / 3230 m/s, 7850 kg/m³

TEST(AngleBeamTest, SnellAgainstHandCalculation) {
  // Rexolite 2330 m/s into steel shear 3230 m/s: sin θ1 = (2330/3230) sin θ2.
  // 45°: asin(0.721362 · 0.707107) = 30.669°; 60°: asin(0.624717) = 38.661°;
  // 70°: asin(0.677864) = 42.677°.
  EXPECT_NEAR(IncidenceForRefraction(45 * kDeg, 2330, 3230) / kDeg, 30.669,
              1e-3);
  EXPECT_NEAR(IncidenceForRefraction(60 * kDeg, 2330, 3230) / kDeg, 38.661,
              1e-3);
  EXPECT_NEAR(IncidenceForRefraction(70 * kDeg, 2330, 3230) / kDeg, 42.677,
              1e-3);
  EXPECT_NEAR(RefractedAngle(38.66 * kDeg, 2330, 3230) / kDeg, 59.997, 1e-3);
  EXPECT_EQ(RefractedAngle(0.0, 2330, 5920), 0.0);  // longitudinal 0°
  // Beyond the second critical angle asin(2330/3230) = 46.2°: no shear wave.
  EXPECT_TRUE(std::isnan(RefractedAngle(50 * kDeg, 2330, 3230)));
  EXPECT_THROW(IncidenceForRefraction(85 * kDeg, 3230, 2330), InvalidArgument);
}

TEST(AngleBeamTest, ExitPointAndWedgeDelayAgainstHandCalculation) {
  AngleBeamProbe p;
  p.wedge.angle_deg = 38.66;
  p.wedge.height_mm = 8.0;
  const AngleBeam beam(p, Steel());
  const AngleBeamGeometry& g = beam.geometry();
  // 8 · tan 38.66° = 6.4000 mm; 8 / cos 38.66° = 10.2451 mm; / 2.33 mm/µs.
  EXPECT_NEAR(g.exit_offset_mm, 6.4000, 1e-4);
  EXPECT_NEAR(g.wedge_path_mm, 10.2451, 1e-4);
  EXPECT_NEAR(g.wedge_delay_us, 4.3970, 1e-4);
  EXPECT_NEAR(g.refracted_rad / kDeg, 59.997, 1e-3);
  EXPECT_NEAR(beam.wavelength_mm(), 3.23 / 5.0, 1e-12);

  AngleBeamProbe beyond = p;
  beyond.wedge.angle_deg = 50.0;
  try {
    AngleBeam bad(beyond, Steel());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "probe.wedge.angle_deg");
  }
}

TEST(AngleBeamTest, TransmissionAndFreeSurfaceReflection) {
  // Normal incidence, longitudinal: 4 Z1 Z2 / (Z1 + Z2)² with Z1 = 2.4465,
  // Z2 = 46.472 MRayl = 0.19004.
  EXPECT_NEAR(FluidSolidEnergyTransmission(1050, 2330, 0.0, Steel(),
                                           WaveMode::kLongitudinal),
              0.19004, 1e-5);
  EXPECT_EQ(
      FluidSolidEnergyTransmission(1050, 2330, 0.0, Steel(), WaveMode::kShear),
      0.0);
  // Between the critical angles only shear carries energy, less than all.
  const double e60 = FluidSolidEnergyTransmission(1050, 2330, 38.66 * kDeg,
                                                  Steel(), WaveMode::kShear);
  EXPECT_GT(e60, 0.05);
  EXPECT_LT(e60, 1.0);
  EXPECT_EQ(FluidSolidEnergyTransmission(1050, 2330, 38.66 * kDeg, Steel(),
                                         WaveMode::kLongitudinal),
            0.0);
  // Stress-free surface, SV in steel (κ = 1.8328): at 30°, sin θP = 0.9164,
  // (0.8660·0.7337 − 3.3592·0.25) / (0.6354 + 0.8398) = −0.1386; at 45°
  // cos 2θ = 0 gives 1; −1 at normal incidence; |R| = 1 beyond 33.05°.
  EXPECT_NEAR(
      FreeSurfaceReflection(30 * kDeg, Steel(), WaveMode::kShear).real(),
      -0.1386, 1e-4);
  EXPECT_NEAR(
      std::abs(FreeSurfaceReflection(45 * kDeg, Steel(), WaveMode::kShear) -
               1.0),
      0.0, 1e-12);
  EXPECT_NEAR(FreeSurfaceReflection(0.0, Steel(), WaveMode::kShear).real(),
              -1.0, 1e-12);
  EXPECT_NEAR(
      std::abs(FreeSurfaceReflection(60 * kDeg, Steel(), WaveMode::kShear)),
      1.0, 1e-12);
}

TEST(AngleBeamTest, NormalIncidenceMatchesTheExactPiston) {
  // A "wedge" of the solid's own longitudinal speed at 0°: the beam is the
  // piston's, exact on axis: |exp(ikz) − exp(ik√(z² + a²))|.
  AngleBeamProbe p;
  p.mode = WaveMode::kLongitudinal;
  p.wedge.angle_deg = 0.0;
  p.wedge.velocity_m_per_s = 5920.0;
  p.wedge.height_mm = 1.0;
  const AngleBeam beam(p, Steel());
  const double a = 0.5 * p.element_diameter_mm;
  const double k = 2 * kPi * 5.0 / 5.92;
  const double near = a * a / (5.92 / 5.0);  // 8.5 mm
  for (double z = 0.75 * near; z < 6 * near; z += 0.25 * near) {
    const double total = z + 1.0;
    const double exact = std::abs(std::polar(1.0, k * total) -
                                  std::polar(1.0, k * std::hypot(total, a)));
    const double mgb = std::abs(AngleBeam::Evaluate(beam.Plane(z), 0.0, 0.0));
    EXPECT_NEAR(mgb, exact, 0.05) << "z = " << total;
  }
}

TEST(AngleBeamTest, FarFieldOnAxisIsThePistonsThroughAstigmaticDistances) {
  AngleBeamProbe p;  // 5 MHz, 6.35 mm, 38.66° Rexolite, 8 mm high
  const AngleBeam beam(p, Steel());
  const double t1 = 38.66 * kDeg, t2 = std::asin(3230.0 / 2330 * std::sin(t1));
  const double ratio = std::cos(t1) / std::cos(t2);
  const double dw = 8.0 / std::cos(t1);
  const double a = 0.5 * 6.35;
  const double rayleigh = kPi * a * a * 5.0 / 2.33;  // k1 a² / 2
  for (double z : {500.0, 1000.0, 3000.0}) {
    const double zx = dw + 3230.0 / 2330 * ratio * ratio * z;
    const double zy = dw + 3230.0 / 2330 * z;
    const double far = rayleigh / std::sqrt(zx * zy);
    EXPECT_NEAR(std::abs(AngleBeam::Evaluate(beam.Plane(z), 0, 0)) / far, 1.0,
                0.01)
        << z;
  }
}

TEST(AngleBeamTest, SquaredLineIntegralMatchesQuadrature) {
  const AngleBeam beam(AngleBeamProbe{}, Steel());
  for (double z : {10.0, 40.0, 90.0}) {
    const AngleBeamPlane plane = beam.Plane(z);
    for (double x : {0.0, 1.5}) {
      std::complex<double> sum = 0.0;
      const double h = 0.002;
      for (double y = -40.0; y <= 40.0; y += h) {
        const std::complex<double> d = AngleBeam::Evaluate(plane, x, y);
        sum += d * d * h;
      }
      const std::complex<double> analytic =
          AngleBeam::SquaredLineIntegral(plane, x);
      EXPECT_LT(std::abs(sum - analytic), 1e-6 + 1e-4 * std::abs(analytic))
          << z << " " << x;
    }
  }
}

TEST(AngleBeamTest, SdhEchoFallsOffInTheFarField) {
  // Far field: D² ∝ 1/z², the illuminated length's Fresnel zone ∝ √z, so the
  // hole's echo falls as z^{-3/2} (without attenuation): −9.03 dB per doubling.
  const AngleBeam beam(AngleBeamProbe{}, Steel());
  const double r = 1.2;
  const double a1 = std::abs(beam.InfiniteSdhEcho(400.0, r));
  const double a2 = std::abs(beam.InfiniteSdhEcho(800.0, r));
  EXPECT_NEAR(20 * std::log10(a2 / a1), -9.03, 0.3);
  EXPECT_THROW(beam.InfiniteSdhEcho(1.0, r), InvalidArgument);
}

}  // namespace
}  // namespace utcell::ultrasound
