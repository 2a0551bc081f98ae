#include "engine/welds/weld_echoes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

#include "engine/core/errors.h"
#include "engine/ultrasound/ascan.h"

namespace utcell::welds {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

using ultrasound::AngleBeam;
using ultrasound::AngleBeamProbe;
using ultrasound::Solid;

ultrasound::AscanSettings Settings() {
  ultrasound::AscanSettings s;
  s.sample_rate_mhz = 100.0;
  s.start_delay_us = 5.0;
  s.record_length_us = 75.0;
  s.noise_rms_counts = 1.0;
  s.seed = 7;
  return s;
}

TEST(WeldEchoesTest, CurvedWallLegsAgainstTheTriangle) {
  // A beam in a plane normal to a pipe's axis, entering at θ from the normal
  // at radius R: it meets radius r after R cos θ − √(r² − R² sin² θ), at an
  // incidence asin(R sin θ / r).
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  Wall wall;
  wall.cylinder = {Eigen::Vector3d::Zero(), Eigen::Vector3d::UnitZ(), 100.0,
                   85.0};
  wall.thickness_mm = 15.0;
  const double t = 45 * kDeg;
  const Eigen::Vector3d dir(-std::cos(t), std::sin(t), 0.0);
  const BeamPath path =
      TraceBeam(wall, beam, Eigen::Vector3d(100, 0, 0), dir, 2);
  ASSERT_EQ(path.legs, 2);
  const double l1 =
      100 * std::cos(t) -
      std::sqrt(85.0 * 85.0 - 100.0 * 100.0 * std::sin(t) * std::sin(t));
  EXPECT_NEAR(path.leg[0].length_mm, l1, 1e-9);
  EXPECT_NEAR(path.leg[0].end_incidence_rad,
              std::asin(100 * std::sin(t) / 85.0), 1e-9);
  // Back out: the chord from radius r at incidence φ to R: by symmetry of the
  // triangle, √(R² − r² sin² φ) − r cos φ.
  const double phi = std::asin(100 * std::sin(t) / 85.0);
  EXPECT_NEAR(
      path.leg[1].length_mm,
      std::sqrt(100.0 * 100.0 - 85.0 * 85.0 * std::sin(phi) * std::sin(phi)) -
          85.0 * std::cos(phi),
      1e-9);
  // At 70° the ray passes above the inner surface (R sin θ = 94 > 85).
  const double t70 = 70 * kDeg;
  const BeamPath miss =
      TraceBeam(wall, beam, Eigen::Vector3d(100, 0, 0),
                Eigen::Vector3d(-std::cos(t70), std::sin(t70), 0.0), 2);
  EXPECT_EQ(miss.legs, 0);
}

TEST(WeldEchoesTest, SdhEchoTimeMatchesTheRayPathWithinOneSample) {
  AngleBeamProbe p;
  p.wedge.angle_deg = 38.66;
  p.wedge.height_mm = 8.0;
  const AngleBeam beam(p, Solid{});
  Wall wall;
  wall.flat = true;
  wall.plane_normal = Eigen::Vector3d(0, 0, -1);
  wall.thickness_mm = 40.0;
  const double depth = 20.0, r = 1.2;
  std::vector<Scatterer> hole;
  for (int j = 0; j < 200; ++j) {
    Scatterer s;
    s.kind = Scatterer::Kind::kCylinder;
    s.p = Eigen::Vector3d(-20.0 + (j + 0.5) * 0.2, 0.0, -depth);
    s.dir = Eigen::Vector3d::UnitX();
    s.radius_mm = r;
    s.size = 0.2;
    hole.push_back(s);
  }
  EchoOptions options;
  options.legs = 1;
  options.grain_db = -std::numeric_limits<double>::infinity();
  const EchoModel model(wall, beam, hole, options);
  // Hand: θ2 = asin(3230/2330 · sin 38.66°) = 59.997°; wedge 8 / cos 38.66° =
  // 10.2451 mm at 2.33 mm/µs; steel 20 / cos θ2 − 1.2 = 38.7978 mm at 3.23.
  const double theta2 = std::asin(3230.0 / 2330.0 * std::sin(38.66 * kDeg));
  const double expected = 2 * 8.0 / std::cos(38.66 * kDeg) / 2.33 +
                          2 * (depth / std::cos(theta2) - r) / 3.23;
  std::vector<ultrasound::Arrival> arrivals;
  model.Arrivals(Eigen::Vector3d(0, depth * std::tan(theta2), 0),
                 Eigen::Vector3d(0, 0, -1), Eigen::Vector3d(0, -1, 0),
                 &arrivals);
  ultrasound::AscanSettings s = Settings();
  s.gain_db = 40.0;
  const ultrasound::AscanSynthesizer synth(s, ultrasound::PulseSpec{5.0, 0.6});
  std::vector<std::int16_t> samples(synth.samples());
  const ultrasound::AscanInfo info = synth.Synthesize(arrivals, 0, samples);
  EXPECT_FALSE(info.saturated);
  const int centre = static_cast<int>((expected - 5.0) * 100.0);
  const EnvelopePeak peak =
      FindEnvelopePeak(samples, centre - 200, centre + 200);
  EXPECT_GT(peak.value, 100.0);
  const double measured = 5.0 + peak.index / 100.0;
  EXPECT_NEAR(measured, expected, 0.01);  // one sample at 100 MS/s
}

TEST(WeldEchoesTest, DacIsMonotonicAndWithinOneDbOfTheModel) {
  const AngleBeam beam(AngleBeamProbe{}, Solid{});
  const CalibrationBlock block;  // 2.4 mm SDHs at 10..50 mm in 60 mm
  const DacCurve dac = CalibrateDac(beam, block, Settings());
  ASSERT_EQ(dac.points.size(), 5u);
  for (std::size_t i = 0; i < dac.points.size(); ++i) {
    const DacPoint& p = dac.points[i];
    EXPECT_NEAR(20 * std::log10(p.amplitude / p.model_amplitude), 0.0, 1.0)
        << p.depth_mm;
    if (i > 0) {
      EXPECT_LT(p.amplitude, dac.points[i - 1].amplitude);
    }
    // Peaked about where the model peaks (the beam's spread favours the
    // shorter paths: in front of depth · tan θ); the peak is flat within
    // 0.2 dB over ±1 mm at 40–50 mm, where the noise picks the position.
    EXPECT_NEAR(p.peak_offset_mm, p.model_offset_mm, 1.01);
    EXPECT_LT(p.peak_offset_mm,
              p.depth_mm * std::tan(beam.geometry().refracted_rad) + 0.41);
  }
  // The echo dynamic's middle is nearer depth · tan θ than its peak: the
  // beam's decay with distance skews it towards the shorter paths.
  for (const DacPoint& p : dac.points) {
    const double nominal = p.depth_mm * std::tan(beam.geometry().refracted_rad);
    EXPECT_LE(std::abs(p.centre_offset_mm - nominal),
              std::abs(p.peak_offset_mm - nominal) + 0.2);
  }
  // The gain puts the largest point at 80 % of 2047 counts (±1 dB).
  EXPECT_NEAR(20 * std::log10(dac.points[0].peak_counts / (0.8 * 2047)), 0.0,
              1.0);
  // TCG: the reference gain at the first point, more for the later ones.
  EXPECT_NEAR(dac.TcgGainDb(dac.points[0].time_us), dac.reference_gain_db,
              1e-9);
  EXPECT_GT(dac.TcgGainDb(dac.points[4].time_us), dac.reference_gain_db + 3.0);
  CalibrationBlock bad = block;
  bad.hole_depths_mm = {59.5};
  EXPECT_THROW(CalibrateDac(beam, bad, Settings()), InvalidArgument);
}

}  // namespace
}  // namespace utcell::welds
