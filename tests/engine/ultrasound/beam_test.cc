#include "engine/ultrasound/beam.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

// Seed 000 §5.1: 2.25 MHz, 12.7 mm unfocused immersion probe in water.
const Probe kPaperProbe{2.25, 12.7};
const Material& Water() { return *FindMaterial("water"); }

double Db(double ratio) { return 20.0 * std::log10(ratio); }

TEST(BeamTest, NearFieldAndLastMaximum) {
  EXPECT_NEAR(NearFieldLengthMm(kPaperProbe, Water()), 61.30, 0.01);
  EXPECT_NEAR(LastOnAxisMaximumMm(kPaperProbe, Water()), 61.14, 0.01);
  const MgbBeam beam(kPaperProbe, Water());
  EXPECT_NEAR(beam.wavelength_mm(), 0.6578, 1e-4);
  EXPECT_NEAR(beam.wavenumber_per_mm() * beam.radius_mm(), 60.66, 0.01);
  EXPECT_NEAR(beam.rayleigh_distance_mm(), 192.6, 0.1);
}

TEST(BeamTest, ExactOnAxisMaximaAndZeros) {
  // Reference §1: maxima (|p| = 2) and zeros of the exact piston field.
  for (double z : {61.14, 19.94, 11.44, 7.61, 5.33}) {
    EXPECT_NEAR(std::abs(ExactOnAxisPressure(kPaperProbe, Water(), z)), 2.0,
                1e-3)
        << z;
  }
  // Positions are rounded to 0.01 mm and the field is steep near the face.
  for (double z : {30.32, 14.67, 9.23, 6.35, 4.49}) {
    EXPECT_LT(std::abs(ExactOnAxisPressure(kPaperProbe, Water(), z)), 0.02)
        << z;
  }
  EXPECT_THROW(ExactOnAxisPressure(kPaperProbe, Water(), -1.0),
               InvalidArgument);
}

TEST(BeamTest, OptimalWaterPathCoversThePapersWindow) {
  const WaterPathWindow w = OptimalWaterPath(kPaperProbe, Water());
  EXPECT_NEAR(w.peak_mm, 61.14, 0.01);
  // The paper's 58–70 mm lies inside the 0.2 dB window, and its far end is
  // close to the window's (the near side is flatter: the window starts at ~53.8
  // mm).
  EXPECT_LE(w.lo_mm, 58.0);
  EXPECT_GE(w.hi_mm, 70.0);
  EXPECT_NEAR(w.hi_mm, 70.0, 1.0);
  // Over 58–70 mm the exact |p| stays within 0.17 dB of its peak, reaching it
  // at 70.
  double worst = 0.0;
  for (double z = 58.0; z <= 70.0; z += 0.01) {
    worst = std::min(
        worst,
        Db(std::abs(ExactOnAxisPressure(kPaperProbe, Water(), z)) / 2.0));
  }
  EXPECT_NEAR(worst, -0.17, 0.005);
  const WaterPathWindow w017 = OptimalWaterPath(kPaperProbe, Water(), 0.17);
  EXPECT_NEAR(w017.hi_mm, 70.0, 0.1);
  // Reference §1: −1 dB 47.0–87.4 mm, −3 dB 40.6–122.3 mm.
  const WaterPathWindow w1 = OptimalWaterPath(kPaperProbe, Water(), 1.0);
  EXPECT_NEAR(w1.lo_mm, 47.0, 0.1);
  EXPECT_NEAR(w1.hi_mm, 87.4, 0.1);
  const WaterPathWindow w3 = OptimalWaterPath(kPaperProbe, Water(), 3.0);
  EXPECT_NEAR(w3.lo_mm, 40.6, 0.1);
  EXPECT_NEAR(w3.hi_mm, 122.3, 0.1);
  EXPECT_THROW(OptimalWaterPath(kPaperProbe, Water(), 0.0), InvalidArgument);
}

TEST(BeamTest, CoefficientSumsAreOne) {
  for (MgbSet set : {MgbSet::k15, MgbSet::k10}) {
    std::complex<double> sum = 0.0;
    for (const auto& a : MgbA(set)) sum += a;
    EXPECT_NEAR(std::abs(sum - 1.0), 0.0, 0.03);
  }
  EXPECT_EQ(MgbA(MgbSet::k15).size(), 15u);
  EXPECT_EQ(MgbB(MgbSet::k10).size(), 10u);
}

// Error of the MGB on-axis |p| against the exact piston, relative to the
// on-axis maximum (2 rho c v0), worst over [z0, z1].
double WorstOnAxisError(MgbSet set, double z0, double z1) {
  const MgbBeam beam(kPaperProbe, Water(), set);
  double worst = 0.0;
  for (double z = z0; z <= z1; z += 0.05) {
    const double exact = std::abs(ExactOnAxisPressure(kPaperProbe, Water(), z));
    const double mgb = std::abs(beam.Pressure(0.0, 0.0, z));
    worst = std::max(worst, std::abs(mgb - exact) / 2.0);
  }
  return worst;
}

TEST(BeamTest, MgbOnAxisAgreesWithExactPiston) {
  // Measured relative to the on-axis maximum. With the printed coefficients the
  // agreement is within 1 % from 40 mm (0.65 N) on; between 20 and 40 mm,
  // around the zero at 30.3 mm, the error reaches 3.3 % (at 25.7 mm), so the
  // reference's "~1 % for z >= 20 mm" holds only for z >= 40 mm here.
  for (MgbSet set : {MgbSet::k15, MgbSet::k10}) {
    EXPECT_LT(WorstOnAxisError(set, 40.0, 500.0), 0.01);
    EXPECT_LT(WorstOnAxisError(set, 20.0, 500.0), 0.035);
  }
  // Pointwise inside the optimal window: within 0.2 %.
  const MgbBeam beam(kPaperProbe, Water());
  for (double z = 53.0; z <= 72.0; z += 0.5) {
    const double exact = std::abs(ExactOnAxisPressure(kPaperProbe, Water(), z));
    EXPECT_NEAR(std::abs(beam.Pressure(0, 0, z)) / exact, 1.0, 0.002) << z;
  }
  // It fails close to the probe (z ≲ 0.2 N), as expected of the paraxial model.
  EXPECT_GT(WorstOnAxisError(MgbSet::k15, 5.0, 12.0), 0.2);
}

TEST(BeamTest, MinusSixDbBeamDiameterAt61mm) {
  const MgbBeam beam(kPaperProbe, Water());
  // Reference §1: about 5.2 mm (we get 5.13 mm).
  EXPECT_NEAR(BeamDiameterMm(beam, beam.Plane(61.0), 6.0), 5.2, 0.1);
  // The beam widens in the far field.
  EXPECT_GT(BeamDiameterMm(beam, beam.Plane(200.0)),
            BeamDiameterMm(beam, beam.Plane(100.0)));
}

TEST(BeamTest, GridMatchesPointwiseEvaluation) {
  const MgbBeam beam(kPaperProbe, Water());
  const BeamPlane plane = beam.Plane(75.0);
  std::vector<double> xs, ys;
  for (int i = 0; i < 23; ++i) xs.push_back(-9.0 + 0.8 * i);
  for (int j = 0; j < 17; ++j) ys.push_back(-7.0 + 0.9 * j);
  std::vector<std::complex<double>> scratch(15 * (xs.size() + ys.size()));
  std::vector<std::complex<double>> out(xs.size() * ys.size());
  MgbBeam::EvaluateGrid(plane, xs, ys, scratch, out);
  for (std::size_t j = 0; j < ys.size(); ++j) {
    for (std::size_t i = 0; i < xs.size(); ++i) {
      const auto expected = beam.Pressure(xs[i], ys[j], 75.0);
      EXPECT_NEAR(std::abs(out[j * xs.size() + i] - expected), 0.0, 1e-12);
    }
  }
  std::vector<std::complex<double>> small(3);
  EXPECT_THROW(MgbBeam::EvaluateGrid(plane, xs, ys, small, out),
               InvalidArgument);
}

TEST(BeamTest, RadialSymmetryOnRandomPoints) {
  const MgbBeam beam(kPaperProbe, Water());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-8.0, 8.0), uz(20.0, 300.0);
  for (int i = 0; i < 200; ++i) {
    const double x = u(rng), y = u(rng), z = uz(rng);
    const double r = std::hypot(x, y);
    EXPECT_NEAR(std::abs(beam.Pressure(x, y, z) - beam.Pressure(r, 0.0, z)),
                0.0, 1e-12);
  }
}

TEST(BeamTest, LayerCountsAsScaledWaterPath) {
  const MgbBeam beam(kPaperProbe, Water());
  const Material& pmma = *FindMaterial("pmma");
  const Material& water = Water();
  const PathSegment path[] = {{&water, 40.0}, {&pmma, 12.0}, {&water, 30.0}};
  const BeamPlane after = beam.PlaneAfter(path);
  const double equivalent = 40.0 + 12.0 * 2.70 / 1.48 + 30.0;
  EXPECT_NEAR(after.z_equivalent_mm, equivalent, 1e-9);
  const double zw = water.impedance_mrayl(), zp = pmma.impedance_mrayl();
  EXPECT_NEAR(after.amplitude, 4.0 * zp * zw / ((zw + zp) * (zw + zp)), 1e-12);
  // Same Gaussian shape as water alone at the equivalent distance.
  const BeamPlane in_water = beam.Plane(equivalent);
  for (double x : {0.0, 1.0, 2.5, 4.0}) {
    EXPECT_NEAR(std::abs(MgbBeam::Evaluate(after, x, 0.0)),
                after.amplitude * std::abs(MgbBeam::Evaluate(in_water, x, 0.0)),
                1e-12);
  }
  const PathSegment bad[] = {{nullptr, 1.0}};
  EXPECT_THROW(beam.PlaneAfter(bad), InvalidArgument);
}

TEST(BeamTest, RejectsInvalidProbes) {
  EXPECT_THROW(MgbBeam(Probe{0.0, 12.7}, Water()), InvalidArgument);
  EXPECT_THROW(MgbBeam(Probe{2.25, -1.0}, Water()), InvalidArgument);
  const MgbBeam beam(kPaperProbe, Water());
  EXPECT_THROW(beam.Plane(-1.0), InvalidArgument);
  EXPECT_THROW(BeamDiameterMm(beam, beam.Plane(61.0), 0.0), InvalidArgument);
}

}  // namespace
}  // namespace utcell::ultrasound
