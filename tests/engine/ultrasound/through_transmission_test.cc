#include "engine/ultrasound/through_transmission.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <map>
#include <random>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

// The paper's cell: wall normal to W's z axis at z = 0, thickness d;
// transmitter 61 mm in front looking along +z, receiver 61 mm behind looking
// back along −z.
ThroughTransmissionSetup PaperSetup(const char* wall, double thickness) {
  ThroughTransmissionSetup s;
  s.transmitter = {2.25, 12.7};
  s.receiver = {2.25, 12.7};
  s.water = *FindMaterial("water");
  s.wall.material = *FindMaterial(wall);
  s.wall.thickness_mm = thickness;
  s.nominal_water_path_tx_mm = 61.0;
  s.nominal_water_path_rx_mm = 61.0;
  return s;
}

Eigen::Isometry3d Transmitter(double z1) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(0, 0, -z1);
  return X;
}

// Looking back along −z: rotation of π about x.
Eigen::Isometry3d Receiver(double thickness, double z2, double dx = 0.0,
                           double tilt_rad = 0.0) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(tilt_rad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = Eigen::Vector3d(dx, 0, thickness + z2);
  return X;
}

TEST(ThroughTransmissionTest, PmmaWallFactors) {
  const ThroughTransmissionModel model(PaperSetup("pmma", 12.0));
  const auto r = model.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0));
  EXPECT_NEAR(r.water_path_tx_mm, 61.0, 1e-9);
  EXPECT_NEAR(r.wall_path_mm, 12.0, 1e-9);
  EXPECT_NEAR(r.water_path_rx_mm, 61.0, 1e-9);
  EXPECT_NEAR(r.transmission, 0.87, 0.005);
  EXPECT_NEAR(r.time_of_flight_us, 122.0 / 1.48 + 12.0 / 2.70, 1e-9);
  EXPECT_NEAR(r.time_of_flight_us, model.NominalTimeOfFlightUs(), 1e-9);
  EXPECT_NEAR(r.attenuation,
              AttenuationFactor(*FindMaterial("water"), 122.0, 2.25) *
                  AttenuationFactor(*FindMaterial("pmma"), 12.0, 2.25),
              1e-12);
  EXPECT_NEAR(r.misalignment, 1.0, 1e-9);
  EXPECT_EQ(r.shadow, std::complex<double>(1.0));
  ASSERT_EQ(r.arrival_count, 3);
  EXPECT_NEAR(r.arrivals[1].time_us - r.arrivals[0].time_us, 24.0 / 2.70, 1e-9);
  // Echo: R² and two more wall passes, diffraction at a longer distance.
  const double ratio =
      std::abs(r.arrivals[1].amplitude / r.arrivals[0].amplitude);
  const double plane_wave =
      0.1337 * AttenuationFactor(*FindMaterial("pmma"), 24.0, 2.25);
  EXPECT_NEAR(ratio / plane_wave, 1.0, 0.15);
  EXPECT_LT(std::abs(r.arrivals[2].amplitude),
            std::abs(r.arrivals[1].amplitude));
}

TEST(ThroughTransmissionTest, DiffractionMatchesFinerQuadrature) {
  ThroughTransmissionSetup coarse = PaperSetup("pmma", 12.0);
  ThroughTransmissionSetup fine = coarse;
  fine.radial_nodes = 24;
  fine.angular_nodes = 96;
  const ThroughTransmissionModel a(coarse), b(fine);
  for (double dx : {0.0, 1.5, 3.0}) {
    for (double tilt : {0.0, 0.02}) {
      const auto ra =
          a.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0, dx, tilt));
      const auto rb =
          b.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0, dx, tilt));
      EXPECT_NEAR(std::abs(ra.diffraction - rb.diffraction), 0.0,
                  2e-3 * std::abs(rb.diffraction))
          << dx << " " << tilt;
    }
  }
}

TEST(ThroughTransmissionTest, MisalignmentReducesAmplitudeMonotonically) {
  const ThroughTransmissionModel model(PaperSetup("gfrp", 25.0));
  double previous = 1.0 + 1e-9;
  for (double dx = 0.0; dx <= 8.0; dx += 0.5) {
    const auto r = model.Evaluate(Transmitter(61.0), Receiver(25.0, 61.0, dx));
    EXPECT_NEAR(r.lateral_offset_mm, dx, 1e-9);
    EXPECT_LT(r.misalignment, previous) << dx;
    previous = r.misalignment;
  }
  previous = 1.0 + 1e-9;
  for (double tilt_deg = 0.0; tilt_deg <= 4.0; tilt_deg += 0.5) {
    const auto r = model.Evaluate(
        Transmitter(61.0), Receiver(25.0, 61.0, 0.0, tilt_deg * M_PI / 180.0));
    EXPECT_NEAR(r.tilt_rad, tilt_deg * M_PI / 180.0, 1e-9);
    EXPECT_LT(r.misalignment, previous) << tilt_deg;
    previous = r.misalignment;
  }
  // Tolerance of about 3 mm reported for twin-robot work (reference §6): 3 mm
  // offset costs a few dB, not the whole signal.
  const auto r3 = model.Evaluate(Transmitter(61.0), Receiver(25.0, 61.0, 3.0));
  EXPECT_GT(20 * std::log10(r3.misalignment), -6.0);
  EXPECT_LT(20 * std::log10(r3.misalignment), -0.5);
}

TEST(ThroughTransmissionTest, GfrpTimeOfFlight) {
  const ThroughTransmissionModel model(PaperSetup("gfrp", 25.0));
  const auto r = model.Evaluate(Transmitter(61.0), Receiver(25.0, 61.0));
  EXPECT_NEAR(r.time_of_flight_us, 122.0 / 1.48 + 25.0 / 3.2, 1e-9);
}

TEST(ThroughTransmissionTest, TiltedIncidenceRefracts) {
  const ThroughTransmissionModel model(PaperSetup("pmma", 12.0));
  Eigen::Isometry3d X_WTx = Eigen::Isometry3d::Identity();
  const double theta = 5.0 * M_PI / 180.0;
  X_WTx.linear() =
      Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitY()).toRotationMatrix();
  X_WTx.translation() = -61.0 * X_WTx.linear().col(2);
  const double sin2 = std::sin(theta) * 2.70 / 1.48;
  Eigen::Isometry3d X_WRx = Receiver(12.0, 61.0);
  X_WRx.linear() =
      X_WTx.linear() * Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX());
  const double shift = 12.0 * sin2 / std::sqrt(1 - sin2 * sin2);
  X_WRx.translation() =
      Eigen::Vector3d(shift, 0, 12.0) + 61.0 * X_WTx.linear().col(2);
  const auto r = model.Evaluate(X_WTx, X_WRx);
  EXPECT_NEAR(r.water_path_tx_mm, 61.0, 1e-9);
  EXPECT_NEAR(r.incidence_angle_rad, theta, 1e-12);
  EXPECT_NEAR(r.wall_path_mm, 12.0 / std::sqrt(1 - sin2 * sin2), 1e-9);
  EXPECT_NEAR(r.water_path_rx_mm, 61.0, 1e-9);
  EXPECT_NEAR(r.lateral_offset_mm, 0.0, 1e-9);
}

TEST(ThroughTransmissionTest, DefectShadowing) {
  ThroughTransmissionSetup setup = PaperSetup("pmma", 12.0);
  setup.defect_planes_mm = {67.0};  // 6 mm deep in the wall
  const ThroughTransmissionModel model(setup);
  ASSERT_EQ(model.kernels().size(), 1u);
  BeamDefect defect;
  defect.z_mm = 67.0;
  double previous = 1.0 + 1e-9;
  for (double d : {1.0, 2.0, 4.0, 6.0, 10.0}) {
    defect.diameter_mm = d;
    const BeamDefect list[] = {defect};
    const auto r =
        model.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0), list);
    EXPECT_LT(std::abs(r.shadow), previous);
    previous = std::abs(r.shadow);
    EXPECT_NEAR(std::abs(r.arrivals[0].amplitude),
                std::abs(r.shadow) * r.transmission * r.attenuation *
                    std::abs(r.diffraction),
                1e-12);
  }
  defect.center_x_mm = 100.0;
  const BeamDefect outside[] = {defect};
  EXPECT_EQ(
      model.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0), outside).shadow,
      std::complex<double>(1.0));
  defect.z_mm = 30.0;
  const BeamDefect off_plane[] = {defect};
  EXPECT_THROW(
      model.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0), off_plane),
      InvalidArgument);
}

TEST(ThroughTransmissionTest, RejectsImpossibleGeometry) {
  const ThroughTransmissionModel model(PaperSetup("pmma", 12.0));
  // Transmitter looking away from the wall.
  Eigen::Isometry3d away = Receiver(0.0, -61.0);
  EXPECT_THROW(model.Evaluate(away, Receiver(12.0, 61.0)), Infeasible);
  // Receiver facing the same way as the transmitter.
  Eigen::Isometry3d same = Transmitter(61.0);
  same.translation().z() = 80.0;
  EXPECT_THROW(model.Evaluate(Transmitter(61.0), same), Infeasible);
  ThroughTransmissionSetup bad = PaperSetup("pmma", 0.0);
  EXPECT_THROW(ThroughTransmissionModel{bad}, InvalidArgument);
}

// Fast path: the tabulated face average against the quadrature over random
// misalignments (offset, tilt, azimuth, water-path changes).
TEST(ThroughTransmissionTest, DiffractionCacheMatchesQuadrature) {
  const ThroughTransmissionModel model(PaperSetup("pmma", 12.0));
  DiffractionCache cache(model);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> off(0.0, 5.0), tilt(0.0, 0.08),
      ang(-M_PI, M_PI), dz(-2.0, 2.0);
  double worst = 0.0;
  for (int i = 0; i < 60; ++i) {
    Eigen::Isometry3d X_WRx = Receiver(12.0, 61.0 + dz(rng), 0.0, tilt(rng));
    const double a = ang(rng), o = off(rng);
    X_WRx.translation().x() += o * std::cos(a);
    X_WRx.translation().y() += o * std::sin(a);
    X_WRx.linear() =
        Eigen::AngleAxisd(ang(rng), Eigen::Vector3d::UnitZ()).matrix() *
        X_WRx.linear();
    const Eigen::Isometry3d X_WTx = Transmitter(61.0 + dz(rng));
    const auto fast = model.Evaluate(X_WTx, X_WRx, {}, &cache);
    const auto exact2 = model.Evaluate(X_WTx, X_WRx);
    // The direct arrival of a coaxial receiver at the same distance.
    const double coaxial =
        std::abs(exact2.arrivals[0].amplitude) / exact2.misalignment;
    ASSERT_EQ(fast.arrival_count, exact2.arrival_count);
    for (int n = 0; n < fast.arrival_count; ++n) {
      const double err =
          std::abs(fast.arrivals[n].amplitude - exact2.arrivals[n].amplitude) /
          coaxial;
      worst = std::max(worst, err);
      EXPECT_EQ(fast.arrivals[n].time_us, exact2.arrivals[n].time_us);
    }
    EXPECT_NEAR(fast.misalignment, exact2.misalignment, 0.003);
    EXPECT_EQ(fast.lateral_offset_mm, exact2.lateral_offset_mm);
  }
  EXPECT_LT(worst, 0.003);  // of the coaxial amplitude
  EXPECT_GT(cache.nodes_computed(), 0u);
  EXPECT_EQ(cache.exact_fallbacks(), 0u);
}

// The canonical face average is Evaluate's diffraction for that geometry, and
// exact at the table nodes.
TEST(ThroughTransmissionTest, FaceAverageCanonicalGeometry) {
  const ThroughTransmissionModel model(PaperSetup("pmma", 12.0));
  const double tilt = 0.02;
  const auto r =
      model.Evaluate(Transmitter(61.0), Receiver(12.0, 61.0, 1.2, tilt));
  const double cw = model.setup().water.velocity_mm_per_us();
  const double cm = model.setup().wall.material.velocity_mm_per_us();
  const double z =
      r.water_path_tx_mm + (cm / cw) * r.wall_path_mm + r.water_path_rx_mm;
  // Receiver offset along +x, its axis Ry(tilt)·(−z): −w leans towards +x,
  // so the tilt's azimuth from the offset direction is 0.
  const std::complex<double> d =
      model.FaceAverage(z, r.lateral_offset_mm, r.tilt_rad, 0.0);
  const std::complex<double> d_opposite =
      model.FaceAverage(z, r.lateral_offset_mm, r.tilt_rad, M_PI);
  EXPECT_GT(std::abs(d_opposite - d), 1e-3);
  EXPECT_NEAR(std::abs(d - r.diffraction), 0.0, 1e-9 * std::abs(d));
  DiffractionGrid grid;
  DiffractionCache cache(model, grid);
  const double zn = 100 * grid.z_step_mm, on = 5 * grid.offset_step_mm,
               tn = 3 * grid.tilt_step_rad, an = 4 * M_PI / grid.azimuth_steps;
  EXPECT_NEAR(std::abs(cache.FaceAverage(zn, on, tn, an) -
                       model.FaceAverage(zn, on, tn, an)),
              0.0, 1e-12);
  EXPECT_THROW(DiffractionCache(model, DiffractionGrid{.z_step_mm = 0.0}),
               InvalidArgument);
  DiffractionCache other(model);
  const ThroughTransmissionModel model2(PaperSetup("pmma", 10.0));
  EXPECT_THROW(
      model2.Evaluate(Transmitter(61.0), Receiver(10.0, 61.0), {}, &other),
      InvalidArgument);
}

// The cache's cell memo changes nothing: every lookup equals, to the bit,
// the multilinear interpolation of the quadrature at the 16 corners of its
// cell (corners of weight < 1e-12 skipped, the azimuth ignored at zero
// offset or tilt), and the cache integrates exactly the nodes that
// interpolation needs. Lookups cluster (memo hits) and jump (evictions, 64
// slots), as along a scan with position noise.
TEST(ThroughTransmissionTest, DiffractionCacheMemoIsExact) {
  const ThroughTransmissionModel model(PaperSetup("pmma", 12.0));
  const DiffractionGrid g;
  DiffractionCache cache(model, g);
  std::map<std::array<std::int64_t, 4>, std::complex<double>> nodes;
  auto node = [&](std::array<std::int64_t, 4> k) {
    if (k[1] == 0 || k[2] == 0) k[3] = 0;
    auto it = nodes.find(k);
    if (it == nodes.end()) {
      it = nodes
               .emplace(k, model.FaceAverage(k[0] * g.z_step_mm,
                                             k[1] * g.offset_step_mm,
                                             k[2] * g.tilt_step_rad,
                                             k[3] * (M_PI / g.azimuth_steps)))
               .first;
    }
    return it->second;
  };
  auto reference = [&](double z, double o, double t, double a) {
    const double xs[4] = {z / g.z_step_mm, o / g.offset_step_mm,
                          t / g.tilt_step_rad, a / (M_PI / g.azimuth_steps)};
    std::array<std::int64_t, 4> i0;
    double f[4];
    for (int d = 0; d < 4; ++d) {
      i0[d] = static_cast<std::int64_t>(std::floor(xs[d]));
      f[d] = xs[d] - static_cast<double>(i0[d]);
    }
    std::complex<double> sum = 0.0;
    for (int c = 0; c < 16; ++c) {
      double w = 1.0;
      std::array<std::int64_t, 4> k;
      for (int d = 0; d < 4; ++d) {
        const bool up = (c >> d) & 1;
        w *= up ? f[d] : 1.0 - f[d];
        k[d] = i0[d] + (up ? 1 : 0);
      }
      if (w < 1e-12) continue;
      sum += w * node(k);
    }
    return sum;
  };
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double z = 140.0, o = 0.3, t = 0.004, a = 1.0;
  for (int i = 0; i < 400; ++i) {
    if (i % 50 == 0) {  // jump elsewhere
      z = 120.0 + 40.0 * u(rng);
      o = 2.0 * u(rng);
      t = 0.02 * u(rng);
      a = 3.0 * u(rng);
    }
    const double zi = z + 0.3 * u(rng),
                 oi = (i % 7 == 0) ? 0.0 : o + 0.1 * u(rng);
    const double ti = (i % 5 == 0) ? 0.0 : t + 0.001 * u(rng);
    const double ai = a + 0.05 * u(rng);
    for (const double extra : {0.0, 2.0 * 12.0 * 2.7 / 1.48}) {
      const std::complex<double> fast =
          cache.FaceAverage(zi + extra, oi, ti, ai);
      const std::complex<double> ref = reference(zi + extra, oi, ti, ai);
      ASSERT_EQ(fast.real(), ref.real()) << i;
      ASSERT_EQ(fast.imag(), ref.imag()) << i;
    }
  }
  EXPECT_EQ(cache.nodes_computed(), nodes.size());
  EXPECT_EQ(cache.exact_fallbacks(), 0u);
}

}  // namespace
}  // namespace utcell::ultrasound
