#include "engine/welds/weld_scan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <string>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

using ultrasound::AngleBeam;
using ultrasound::AngleBeamProbe;

ultrasound::Solid SolidOf(const WallMaterial& m, double f_mhz) {
  const double np = 0.11512925464970229;  // per dB
  const double scale =
      std::pow(f_mhz / m.attenuation_ref_mhz, m.attenuation_exponent);
  return {m.longitudinal_m_per_s, m.shear_m_per_s, m.density_kg_per_m3,
          m.longitudinal_db_per_mm * scale * np,
          m.shear_db_per_mm * scale * np};
}

ultrasound::AscanSettings Settings() {
  ultrasound::AscanSettings s;
  s.sample_rate_mhz = 50.0;
  s.start_delay_us = 5.0;
  s.record_length_us = 75.0;
  s.noise_rms_counts = 1.0;
  s.seed = 11;
  return s;
}

struct Expected {
  double s, y, d;
};

// Scans `part` from its +y side with a 60° shear probe calibrated on the
// block, and checks one indication per expected reflector and no other.
void ScanAndCheck(const WeldPart& part, const std::vector<Expected>& expected,
                  const WeldScanSpec& spec,
                  const CalibrationBlock& block = CalibrationBlock{}) {
  const WeldGeometry g(part);
  ValidateDefects(g);
  AngleBeamProbe probe;
  const AngleBeam beam(probe, SolidOf(part.material, probe.frequency_mhz));
  const DacCurve dac = CalibrateDac(beam, block, Settings());
  EchoOptions options;
  options.legs = 2;
  options.grain_db = -40.0;
  const EchoModel model(WallOf(g), beam,
                        DiscretizeDefects(g, beam.wavelength_mm() / 4, 200000),
                        options);
  ultrasound::AscanSettings s = Settings();
  s.gain_db = dac.reference_gain_db - 12.0;  // headroom above the DAC
  const ultrasound::AscanSynthesizer synth(
      s, {probe.frequency_mhz, probe.fractional_bandwidth});
  const WeldScanResult r = ScanWeld(g, model, synth, dac, spec);
  EXPECT_EQ(r.ascans, static_cast<std::size_t>(r.s_count) * r.y_count);
  std::string found;
  for (const WeldIndication& ind : r.indications) {
    found += " (s " + std::to_string(ind.s_mm) + ", y " +
             std::to_string(ind.y_mm) + ", d " + std::to_string(ind.d_mm) + ")";
  }
  SCOPED_TRACE("indications:" + found);
  std::cout << "indications:" << found << "\n";
  // Nothing where there is no defect: noise and grain stay below the
  // recording level.
  ASSERT_EQ(r.indications.size(), expected.size());
  for (const Expected& e : expected) {
    const WeldIndication* best = nullptr;
    for (const WeldIndication& ind : r.indications) {
      if (best == nullptr ||
          std::abs(ind.s_mm - e.s) < std::abs(best->s_mm - e.s)) {
        best = &ind;
      }
    }
    EXPECT_NEAR(best->s_mm, e.s, 1.0);
    EXPECT_NEAR(best->y_mm, e.y, 1.0) << "at s = " << e.s;
    EXPECT_NEAR(best->d_mm, e.d, 1.0) << "at s = " << e.s;
  }
}

// A 12 mm steel wall of `shape` with an SDH, a far-side lack of fusion and a
// root notch along s = 60, 110, 160 mm, scanned from s = 30 to 190: each is
// found where it is, and nothing else.
void ThreeDefectsFoundAndNothingElse(const WeldShape& shape) {
  WeldPart part;
  part.shape = shape;
  part.wall_mm = 12.0;
  part.material = *FindWallMaterial("steel");
  part.defects = {
      {"sdh", 60.0, -3.0, 8.0,
       SideDrilledHole{.diameter_mm = 1.0, .length_mm = 10.0}},
      {"lof", 110.0, 0.0, 9.0,
       LackOfFusion{.side = -1, .height_mm = 2.0, .length_mm = 10.0}},
      {"root", 160.0, -1.0, 0.0,
       Notch{.root = true, .height_mm = 1.5, .length_mm = 10.0}}};
  const WeldGeometry g(part);
  WeldScanSpec spec;
  spec.s_begin_mm = 30.0;
  spec.s_end_mm = 190.0;
  spec.y_near_mm = 11.0;
  spec.y_far_mm = 40.0;
  ScanAndCheck(part,
               {{60.0, -3.0, 8.0},
                {110.0, -g.FusionHalfWidth(9.0), 9.0},
                {160.0, -1.0, 12.0}},
               spec);
}

TEST(WeldScanTest, CircumferentialWeldThreeDefectsFoundAndNothingElse) {
  ThreeDefectsFoundAndNothingElse(
      CircumferentialWeld{.radius_mm = 150.0, .z_mm = 0.0});
}

TEST(WeldScanTest, LongitudinalWeldThreeDefectsFoundAndNothingElse) {
  // The beam runs around the pipe: the wall is curved along it.
  ThreeDefectsFoundAndNothingElse(LongitudinalWeld{.radius_mm = 150.0,
                                                   .azimuth_rad = 0.0,
                                                   .z_start_mm = 0.0,
                                                   .length_mm = 220.0});
}

TEST(WeldScanTest, ElbowWeldThreeDefectsFoundAndNothingElse) {
  // A long-radius elbow (R_b = 1.5 D) on a 100 mm radius pipe, bending
  // towards azimuth 90°, inspected from the torus: a hole at the intrados (s
  // = r·π/2), a near-side lack of fusion seen after the skip off the torus'
  // inner surface at the flank (s = r·π), a root notch on the straight pipe
  // side at the extrados (s = r·3π/2). The job's block (holes at ¼ to 1¾
  // walls), as the inspection job calibrates.
  constexpr double kPi = 3.14159265358979323846;
  WeldPart part;
  part.shape = ElbowWeld{.radius_mm = 100.0,
                         .bend_radius_mm = 300.0,
                         .z_mm = 0.0,
                         .bend_azimuth_rad = kPi / 2};
  part.wall_mm = 12.0;
  part.material = *FindWallMaterial("steel");
  part.defects = {
      {"sdh", 157.0, 3.0, 6.0,
       SideDrilledHole{.diameter_mm = 1.0, .length_mm = 10.0}},
      {"lof", 314.0, 0.0, 7.0,
       LackOfFusion{.side = 1, .height_mm = 2.0, .length_mm = 10.0}},
      {"root", 471.0, -1.0, 0.0,
       Notch{.root = true, .height_mm = 1.5, .length_mm = 10.0}}};
  const WeldGeometry g(part);
  CalibrationBlock block;
  block.thickness_mm = 29.0;
  block.hole_depths_mm = {3.0, 6.0, 9.0, 15.0, 21.0};
  // Each defect's 50 mm of the weld (the defects are 157 mm apart): one
  // indication in each.
  for (const Expected& e :
       {Expected{157.0, 3.0, 6.0}, Expected{314.0, g.FusionHalfWidth(7.0), 7.0},
        Expected{471.0, -1.0, 12.0}}) {
    WeldScanSpec spec;
    spec.s_begin_mm = e.s - 25.0;
    spec.s_end_mm = e.s + 25.0;
    spec.s_step_mm = 2.0;
    spec.y_near_mm = 11.0;
    spec.y_far_mm = 40.0;
    ScanAndCheck(part, {e}, spec, block);
  }
}

TEST(WeldScanTest, BranchWeldThreeDefectsFoundAndNothingElse) {
  // Seed 001's branch (R1 = 300, R2 = 350, z0k = −800), stainless, inspected
  // from the main pipe's 15 mm wall.
  WeldPart part;
  part.shape = BranchWeld{
      .r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0, .gamma_rad = 0.0};
  part.wall_mm = 15.0;
  part.material = *FindWallMaterial("stainless_steel");
  part.bead.cap_width_mm = 24.0;
  part.defects = {
      {"fbh", 200.0, 3.0, 10.0,
       FlatBottomHole{.diameter_mm = 2.0, .tilt_deg = 60.0}},
      {"sdh", 400.0, -2.0, 6.0,
       SideDrilledHole{.diameter_mm = 1.0, .length_mm = 8.0}},
      {"lof", 600.0, 0.0, 7.0,
       LackOfFusion{.side = 1, .height_mm = 2.0, .length_mm = 12.0}}};
  const WeldGeometry g(part);
  WeldScanSpec spec;
  spec.s_begin_mm = 160.0;
  spec.s_end_mm = 640.0;
  spec.y_near_mm = 12.0;
  spec.y_far_mm = 50.0;
  ScanAndCheck(part,
               {{200.0, 3.0, 10.0},
                {400.0, -2.0, 6.0},
                {600.0, g.FusionHalfWidth(7.0), 7.0}},
               spec);
}

}  // namespace
}  // namespace utcell::welds
