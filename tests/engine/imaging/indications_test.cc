#include "engine/imaging/indications.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <numbers>
#include <random>
#include <vector>

#include "engine/core/errors.h"
#include "engine/imaging/cscan.h"
#include "engine/imaging/gate.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/materials.h"
#include "engine/ultrasound/pulse.h"
#include "engine/ultrasound/through_transmission.h"

namespace utcell::imaging {
namespace {

using ultrasound::BeamDefect;

constexpr double kPi = std::numbers::pi;
// Seed 000 §5.2: 12 mm PMMA wall, 2.25 MHz 12.7 mm probes at the optimal water
// path (61 mm, the last on-axis maximum), defects taped on the wall (plane z
// = 61 mm from the transmitter face); mid-wall is the other prepared plane.
constexpr double kWallMm = 12.0;
constexpr double kWaterMm = 61.0;
constexpr double kTapedPlaneMm = kWaterMm;
constexpr double kMidWallPlaneMm = kWaterMm + 0.5 * kWallMm;

std::shared_ptr<const ultrasound::ThroughTransmissionModel> BoxModel() {
  static const auto model = [] {
    ultrasound::ThroughTransmissionSetup s;
    s.transmitter = {2.25, 12.7};
    s.receiver = {2.25, 12.7};
    s.water = *ultrasound::FindMaterial("water");
    s.wall.material = *ultrasound::FindMaterial("pmma");
    s.wall.thickness_mm = kWallMm;
    s.nominal_water_path_tx_mm = kWaterMm;
    s.nominal_water_path_rx_mm = kWaterMm;
    s.defect_planes_mm = {kTapedPlaneMm, kMidWallPlaneMm};
    return std::make_shared<const ultrasound::ThroughTransmissionModel>(s);
  }();
  return model;
}

// A defect in the wall's (u, v) (u = x, v = y of W; the entry face is z = 0).
struct TrueDefect {
  bool disc = true;
  double u_mm = 0.0, v_mm = 0.0, diameter_mm = 0.0;  // disc
  std::vector<double> uv_mm;                         // polygon u0, v0, ...
  double centroid_u_mm() const {
    if (disc) return u_mm;
    double a = 0, cu = 0;
    const std::size_t n = uv_mm.size() / 2;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      const double x =
          uv_mm[2 * i] * uv_mm[2 * j + 1] - uv_mm[2 * j] * uv_mm[2 * i + 1];
      a += x;
      cu += (uv_mm[2 * i] + uv_mm[2 * j]) * x;
    }
    return cu / (3.0 * a);
  }
  double centroid_v_mm() const {
    if (disc) return v_mm;
    double a = 0, cv = 0;
    const std::size_t n = uv_mm.size() / 2;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      const double x =
          uv_mm[2 * i] * uv_mm[2 * j + 1] - uv_mm[2 * j] * uv_mm[2 * i + 1];
      a += x;
      cv += (uv_mm[2 * i + 1] + uv_mm[2 * j + 1]) * x;
    }
    return cv / (3.0 * a);
  }
  double area_mm2() const {
    if (disc) return 0.25 * kPi * diameter_mm * diameter_mm;
    double a = 0;
    const std::size_t n = uv_mm.size() / 2;
    for (std::size_t i = 0; i < n; ++i) {
      const std::size_t j = (i + 1) % n;
      a += uv_mm[2 * i] * uv_mm[2 * j + 1] - uv_mm[2 * j] * uv_mm[2 * i + 1];
    }
    return 0.5 * std::abs(a);
  }
  double equal_area_diameter_mm() const {
    return std::sqrt(4.0 * area_mm2() / kPi);
  }
};

TrueDefect Disc(double u, double v, double d) {
  TrueDefect t;
  t.u_mm = u;
  t.v_mm = v;
  t.diameter_mm = d;
  return t;
}

struct ScanRegion {
  double u0_mm = 0.0, v0_mm = 0.0, length_u_mm = 200.0, length_v_mm = 100.0;
  double pitch_mm = 0.5;
};

// The scan the cell would record: at each raster point (with 0.05 mm rms
// position error, recorded as measured), the forward model gives the arrivals
// for the coaxial probe pair, a per-shot coupling fluctuation of 0.1 dB rms
// scales them, the digitizer synthesis adds 1 count rms of noise and
// quantises to 12 bits, and the default gate reads the peak in dB re full
// scale. The C-scan is those samples gridded at the scan pitch.
Cscan Scan(const ScanRegion& region, const std::vector<TrueDefect>& truth,
           double plane_mm, std::uint64_t seed) {
  const auto model = BoxModel();
  ultrasound::DiffractionCache cache(*model);
  const ultrasound::PulseSpec pulse{2.25, model->setup().fractional_bandwidth};
  const double tof = model->NominalTimeOfFlightUs();
  // Gain for ~80 % FSH in the sound area.
  Eigen::Isometry3d X_WTx = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WRx = Eigen::Isometry3d::Identity();
  X_WRx.linear() = Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).matrix();
  X_WTx.translation() = Eigen::Vector3d(0, 0, -kWaterMm);
  X_WRx.translation() = Eigen::Vector3d(0, 0, kWallMm + kWaterMm);
  const double sound =
      std::abs(model->Evaluate(X_WTx, X_WRx, {}, &cache).arrivals[0].amplitude);
  ultrasound::AscanSettings as;
  as.sample_rate_mhz = 50.0;
  as.record_length_us = 10.0;
  as.start_delay_us = ultrasound::StartDelayForTimeOfFlightUs(tof, 3.0);
  as.gain_db = 20.0 * std::log10(0.8 / (as.reference_fraction * sound));
  as.seed = seed;
  const ultrasound::AscanSynthesizer synth(as, pulse);
  const Gate gate =
      CenteredGate(tof, 2.0 * ultrasound::EnvelopeDuration6dbUs(pulse), 1.0);
  std::vector<std::int16_t> buf(synth.samples());
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> pos_noise(0.0, 0.05), gain_noise(0.0, 0.1);

  const int nu =
      static_cast<int>(std::lround(region.length_u_mm / region.pitch_mm));
  const int nv =
      static_cast<int>(std::lround(region.length_v_mm / region.pitch_mm));
  std::vector<CscanSample> samples;
  samples.reserve(static_cast<std::size_t>(nu + 1) * (nv + 1));
  std::vector<BeamDefect> beam(truth.size());
  std::uint64_t index = 0;
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      const double u = region.u0_mm + i * region.pitch_mm + pos_noise(rng);
      const double v = region.v0_mm + j * region.pitch_mm + pos_noise(rng);
      X_WTx.translation() = Eigen::Vector3d(u, v, -kWaterMm);
      X_WRx.translation() = Eigen::Vector3d(u, v, kWallMm + kWaterMm);
      // The transmitter's beam-plane axes are W's x and y here.
      for (std::size_t k = 0; k < truth.size(); ++k) {
        const TrueDefect& t = truth[k];
        BeamDefect& b = beam[k];
        b.z_mm = plane_mm;
        b.transmission = 0.0;
        if (t.disc) {
          b.shape = BeamDefect::Shape::kDisc;
          b.center_x_mm = t.u_mm - u;
          b.center_y_mm = t.v_mm - v;
          b.diameter_mm = t.diameter_mm;
        } else {
          b.shape = BeamDefect::Shape::kPolygon;
          b.vertices_xy_mm.resize(t.uv_mm.size());
          for (std::size_t q = 0; q < t.uv_mm.size(); q += 2) {
            b.vertices_xy_mm[q] = t.uv_mm[q] - u;
            b.vertices_xy_mm[q + 1] = t.uv_mm[q + 1] - v;
          }
        }
      }
      ultrasound::ThroughTransmissionResult r =
          model->Evaluate(X_WTx, X_WRx, beam, &cache);
      const double g = std::pow(10.0, gain_noise(rng) / 20.0);
      for (int a = 0; a < r.arrival_count; ++a) r.arrivals[a].amplitude *= g;
      synth.Synthesize(r.arrival_span(), index++, buf);
      const AscanView view{buf, as.start_delay_us, as.sample_rate_mhz,
                           synth.full_scale_counts()};
      const GateResult gr = ApplyGate(gate, view, synth.full_scale_counts());
      samples.push_back({u, v, gr.amplitude_db});
    }
  }
  GridSpec grid;
  grid.u0_mm = region.u0_mm;
  grid.v0_mm = region.v0_mm;
  grid.pitch_u_mm = grid.pitch_v_mm = region.pitch_mm;
  grid.width = nu + 1;
  grid.height = nv + 1;
  return GridSamples(samples, grid, Quantity::kAmplitudeDb);
}

// Seed 000 Fig. 13/14: discs of 3, 4, 5 mm and a triangle (base 10 mm, height
// 25 mm) in a 200 × 100 mm region at 0.5 mm pitch.
std::vector<TrueDefect> PaperDefects() {
  TrueDefect tri;
  tri.disc = false;
  tri.uv_mm = {145.0, 37.5, 155.0, 37.5, 150.0, 62.5};
  return {Disc(35.0, 50.0, 3.0), Disc(70.0, 50.0, 4.0), Disc(105.0, 50.0, 5.0),
          tri};
}

const Cscan& PaperScan() {
  static const Cscan scan =
      Scan(ScanRegion{}, PaperDefects(), kTapedPlaneMm, 14);
  return scan;
}

const Indication* Nearest(const IndicationReport& report, double u, double v) {
  const Indication* best = nullptr;
  double best_d = 1e300;
  for (const Indication& i : report.items) {
    const double d = std::hypot(i.center_u_mm - u, i.center_v_mm - v);
    if (d < best_d) {
      best_d = d;
      best = &i;
    }
  }
  return best;
}

void Print(const IndicationReport& rep) {
  std::printf("reference %.3f\n", rep.reference);
  for (const Indication& i : rep.items) {
    std::printf(
        "  (%.2f, %.2f) ext %.1fx%.1f drop %.2f dB D %.3f D6 %.3f Dm %.3f L "
        "%.2f cells %d trunc %d\n",
        i.center_u_mm, i.center_v_mm, i.extent_u_mm, i.extent_v_mm, i.drop_db,
        i.equivalent_diameter_mm, i.equivalent_diameter_6db_mm,
        i.moment_diameter_mm, i.integrated_loss_mm2, i.cells, i.truncated);
  }
}

TEST(IndicationsTest, PaperBoxScanFindsAllFourAndSizesThemWithTheBeam) {
  const Cscan& scan = PaperScan();
  ASSERT_EQ(scan.grid.width, 401);
  ASSERT_EQ(scan.grid.height, 201);
  const BeamSizer sizer(SelectDefectKernel(*BoxModel(), kTapedPlaneMm));
  const IndicationReport rep = FindIndications(scan, sizer);
  Print(rep);
  // All four found and nothing else: no false indication in the sound area
  // (0.1 dB rms coupling noise, 1 count rms electronic noise).
  ASSERT_EQ(rep.items.size(), 4u);
  for (const TrueDefect& t : PaperDefects()) {
    const Indication* ind = Nearest(rep, t.centroid_u_mm(), t.centroid_v_mm());
    ASSERT_NE(ind, nullptr);
    SCOPED_TRACE("defect of equal-area diameter " +
                 std::to_string(t.equal_area_diameter_mm()));
    EXPECT_LT(std::hypot(ind->center_u_mm - t.centroid_u_mm(),
                         ind->center_v_mm - t.centroid_v_mm()),
              1.0);
    EXPECT_NEAR(ind->equivalent_diameter_mm, t.equal_area_diameter_mm(), 0.5);
    EXPECT_NEAR(ind->area_mm2, t.area_mm2(), 0.1 * t.area_mm2());
    EXPECT_FALSE(ind->truncated);
    EXPECT_GT(ind->drop_db, 1.5);
    // The plain −6 dB size under-reports: the discs (no larger than the beam)
    // never reach −6 dB at all; the triangle's −6 dB area is short of its
    // true area by the blurred edge band.
    EXPECT_LT(ind->equivalent_diameter_6db_mm,
              t.equal_area_diameter_mm() - 1.0);
    if (t.disc) {
      EXPECT_EQ(ind->equivalent_diameter_6db_mm, 0.0);
      EXPECT_LT(ind->drop_db, 6.0);
    }
  }
  // The triangle's outline: base 10 mm along u, height 25 mm along v; the
  // 1.5 dB contour runs outside it by about the beam's half width.
  const Indication* tri = Nearest(rep, 150.0, 45.8);
  EXPECT_GT(tri->extent_v_mm, 25.0);
  EXPECT_GT(tri->extent_v_mm, 1.8 * tri->extent_u_mm);
  EXPECT_GT(tri->drop_db, 10.0);

  // The defect depth is unknown in through transmission: sizing with the
  // mid-wall kernel instead of the taped-surface one changes the sizes by
  // less than 0.05 mm for this 12 mm wall.
  const BeamSizer mid(SelectDefectKernel(*BoxModel(), kMidWallPlaneMm));
  const IndicationReport rep_mid = FindIndications(scan, mid);
  ASSERT_EQ(rep_mid.items.size(), 4u);
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_NEAR(rep_mid.items[k].equivalent_diameter_mm,
                rep.items[k].equivalent_diameter_mm, 0.05);
  }
}

// Our own set, same cell and scan: discs of 3–10 mm, two near the edges,
// pairs of 3 mm discs at centre spacings of 5, 7, 9 and 12 mm.
std::vector<TrueDefect> OwnDefects() {
  return {
      Disc(20, 30, 3),  Disc(50, 30, 4),   Disc(80, 30, 5),  Disc(110, 30, 6),
      Disc(140, 30, 8), Disc(175, 30, 10), Disc(20, 70, 3),  Disc(25, 70, 3),
      Disc(60, 70, 3),  Disc(67, 70, 3),   Disc(110, 70, 3), Disc(119, 70, 3),
      Disc(160, 70, 3), Disc(172, 70, 3),  Disc(100, 3, 5),  Disc(197, 92, 6)};
}

const Cscan& OwnScan() {
  static const Cscan scan = Scan(ScanRegion{}, OwnDefects(), kTapedPlaneMm, 5);
  return scan;
}

TEST(IndicationsTest, OwnSetWhatTheMethodCanAndCannotSeparate) {
  const Cscan& scan = OwnScan();
  const BeamSizer sizer(SelectDefectKernel(*BoxModel(), kTapedPlaneMm));
  const IndicationReport rep = FindIndications(scan, sizer);
  Print(rep);
  const std::vector<TrueDefect> truth = OwnDefects();
  // 6 single discs + 1 merged pair + 3 resolved pairs (6) + 2 edge discs.
  ASSERT_EQ(rep.items.size(), 15u);
  // Single discs of 3–10 mm, fully inside: centre within 0.5 mm, beam-aware
  // size within 0.25 mm; the −6 dB size is 0 up to 5 mm (never reached) and
  // still 1.2–1.8 mm short at 6–10 mm.
  for (int k = 0; k < 6; ++k) {
    const TrueDefect& t = truth[k];
    SCOPED_TRACE("disc " + std::to_string(t.diameter_mm));
    const Indication* ind = Nearest(rep, t.u_mm, t.v_mm);
    EXPECT_LT(std::hypot(ind->center_u_mm - t.u_mm, ind->center_v_mm - t.v_mm),
              0.5);
    EXPECT_NEAR(ind->equivalent_diameter_mm, t.diameter_mm, 0.25);
    EXPECT_FALSE(ind->truncated);
    if (t.diameter_mm <= 5.0) {
      EXPECT_EQ(ind->equivalent_diameter_6db_mm, 0.0);
    } else {
      EXPECT_LT(ind->equivalent_diameter_6db_mm, t.diameter_mm - 1.0);
    }
  }
  // CANNOT separate: two 3 mm discs 5 mm apart (2 mm gap) — their shadows
  // merge above the 1.5 dB threshold into one indication at the pair's
  // middle, sized as the disc of their combined area (√2 · 3 = 4.24 mm).
  const Indication* merged = Nearest(rep, 22.5, 70.0);
  EXPECT_LT(std::hypot(merged->center_u_mm - 22.5, merged->center_v_mm - 70.0),
            0.5);
  EXPECT_NEAR(merged->equivalent_diameter_mm, std::sqrt(2.0) * 3.0, 0.25);
  EXPECT_GT(merged->extent_u_mm, 2.0 * merged->extent_v_mm);
  // CAN separate at 7 mm (4 mm gap) and beyond: each disc found on its own,
  // the shared margin split between them, each sized within 0.25 mm and
  // centred within 1.5 mm (the neighbour's tail pulls the centroid outward:
  // by ~1.2 mm at 7 mm spacing, 0.8–0.95 mm at 9 mm, 0.6–0.8 mm at 12 mm:
  // the shared margin splits the tails, it does not unmix them).
  for (const auto& [u, v] : std::vector<std::pair<double, double>>{
           {60, 70}, {67, 70}, {110, 70}, {119, 70}, {160, 70}, {172, 70}}) {
    SCOPED_TRACE("pair member at u = " + std::to_string(u));
    const Indication* ind = Nearest(rep, u, v);
    EXPECT_LT(std::hypot(ind->center_u_mm - u, ind->center_v_mm - v),
              u < 100 ? 1.5 : 1.0);
    EXPECT_NEAR(ind->equivalent_diameter_mm, 3.0, 0.25);
  }
  // At a 1 dB threshold the 7 mm pair merges too (the limit moves with the
  // threshold: lower = more sensitive, less resolving).
  IndicationOptions low;
  low.threshold_db = 1.0;
  const IndicationReport rep_low = FindIndications(scan, sizer, low);
  EXPECT_EQ(rep_low.items.size(), 14u);
  EXPECT_NEAR(Nearest(rep_low, 63.5, 70.0)->equivalent_diameter_mm,
              std::sqrt(2.0) * 3.0, 0.25);
  // Near the edges: a 5 mm disc 3 mm from v = 0 and a 6 mm one 3 mm from the
  // u = 200 edge and 8 mm from v = 100 are found and flagged truncated: part
  // of their shadow lies outside the scan, so they are under-sized (by ~0.35
  // and ~0.4 mm here) and their centroids pulled inward.
  for (int k = 14; k < 16; ++k) {
    const TrueDefect& t = truth[k];
    const Indication* ind = Nearest(rep, t.u_mm, t.v_mm);
    EXPECT_TRUE(ind->truncated);
    EXPECT_LT(ind->equivalent_diameter_mm, t.diameter_mm - 0.1);
    EXPECT_GT(ind->equivalent_diameter_mm, t.diameter_mm - 1.0);
    EXPECT_LT(std::hypot(ind->center_u_mm - t.u_mm, ind->center_v_mm - t.v_mm),
              2.0);
  }
  // A 3 dB threshold misses every 3 mm disc (their largest drop is ~2.2 dB).
  IndicationOptions high;
  high.threshold_db = 3.0;
  const IndicationReport rep_high = FindIndications(scan, sizer, high);
  EXPECT_EQ(rep_high.items.size(), 7u);
  for (const Indication& i : rep_high.items) EXPECT_GT(i.drop_db, 3.0);
}

TEST(IndicationsTest, SizerModelProperties) {
  const BeamSizer sizer(SelectDefectKernel(*BoxModel(), kTapedPlaneMm));
  EXPECT_GT(sizer.support_radius_mm(), 5.0);
  EXPECT_LT(sizer.support_radius_mm(), 30.0);
  // A straight edge on the beam axis blocks half the beam (−6 dB): a 200 mm
  // disc whose edge passes through the axis is nearly that.
  EXPECT_NEAR(sizer.Ratio(200.0, 100.0), 0.5, 0.02);
  EXPECT_LT(sizer.Ratio(200.0, 0.0), 1e-3);
  EXPECT_NEAR(sizer.Ratio(3.0, 40.0), 1.0, 1e-9);
  // Small discs never reach −6 dB: 3, 4, 5 mm centred.
  double last = 1.0;
  for (double d : {3.0, 4.0, 5.0}) {
    const double r = sizer.Ratio(d, 0.0);
    EXPECT_GT(r, 0.5);
    EXPECT_LT(r, last);
    last = r;
  }
  // The predicted loss tends to the disc's area (zeroth moment) and the
  // inverse undoes it.
  double prev = 0.0;
  for (double d : {1.0, 3.0, 5.0, 10.0, 25.0, 40.0}) {
    const double loss = sizer.IntegratedLossMm2(d);
    const double area = 0.25 * kPi * d * d;
    EXPECT_GT(loss, prev);
    prev = loss;
    EXPECT_NEAR(loss, area, 0.03 * area) << d;
    EXPECT_NEAR(sizer.DiameterForLoss(loss), d, 1e-3);
  }
  EXPECT_EQ(sizer.DiameterForLoss(0.0), 0.0);
  EXPECT_EQ(sizer.DiameterForLoss(-1.0), 0.0);
  EXPECT_THROW(sizer.DiameterForLoss(1e9), InvalidArgument);
  EXPECT_THROW(BeamSizer(sizer.kernel(), 1.0), InvalidArgument);
  // A partly transmitting defect (τ = 0.5) loses about half as much.
  const BeamSizer half(sizer.kernel(), 0.5);
  EXPECT_NEAR(half.IntegratedLossMm2(5.0), 0.5 * sizer.IntegratedLossMm2(5.0),
              0.05 * sizer.IntegratedLossMm2(5.0));
}

// A synthetic grid: sound at 0 dB with noise, one blurred dip, a hole of
// no-data cells.
Cscan SyntheticGrid(double noise_db, std::uint64_t seed) {
  Cscan c;
  c.quantity = Quantity::kAmplitudeDb;
  c.grid.pitch_u_mm = c.grid.pitch_v_mm = 0.5;
  c.grid.width = 200;
  c.grid.height = 120;
  c.values.resize(200 * 120);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0.0, noise_db);
  for (int r = 0; r < 120; ++r) {
    for (int col = 0; col < 200; ++col) {
      c.values[r * 200 + col] = -3.0 + n(rng);
    }
  }
  return c;
}

TEST(IndicationsTest, SoundNoiseAndNoDataAreNoIndications) {
  const BeamSizer sizer(SelectDefectKernel(*BoxModel(), kTapedPlaneMm));
  Cscan c = SyntheticGrid(0.2, 3);
  // A no-data hole (missed triggers) in the middle: NaN, never a drop.
  for (int r = 50; r < 70; ++r) {
    for (int col = 90; col < 110; ++col) {
      c.values[r * 200 + col] = std::nan("");
    }
  }
  IndicationReport rep = FindIndications(c, sizer);
  EXPECT_TRUE(rep.items.empty());
  EXPECT_NEAR(rep.reference, -3.0, 0.02);
  // A dip of 4 dB over 6 × 6 cells next to the hole: found, and truncated
  // because its margin meets the no-data cells.
  for (int r = 55; r < 61; ++r) {
    for (int col = 120; col < 126; ++col) c.values[r * 200 + col] -= 4.0;
  }
  rep = FindIndications(c, sizer);
  ASSERT_EQ(rep.items.size(), 1u);
  EXPECT_TRUE(rep.items[0].truncated);
  // The centroid weights max(0, loss) over the margin; with the margin cut on
  // one side by the hole, the clipped noise pulls it away from the hole.
  EXPECT_NEAR(rep.items[0].center_u_mm, 61.25, 1.0);
  EXPECT_NEAR(rep.items[0].center_v_mm, 28.75, 0.3);
  EXPECT_EQ(rep.items[0].cells, 36);
  EXPECT_NEAR(rep.items[0].extent_u_mm, 3.0, 1e-12);
  // min_area_mm2 drops it (9 mm²).
  IndicationOptions big;
  big.min_area_mm2 = 10.0;
  EXPECT_TRUE(FindIndications(c, sizer, big).items.empty());
  // The same in % FSH: 0 dB = 100 %, so -3 dB ~ 70.8 %.
  Cscan fsh = c;
  fsh.quantity = Quantity::kAmplitudePercentFsh;
  for (double& v : fsh.values) v = 100.0 * std::pow(10.0, v / 20.0);
  const IndicationReport rep_fsh = FindIndications(fsh, sizer);
  ASSERT_EQ(rep_fsh.items.size(), 1u);
  EXPECT_NEAR(rep_fsh.items[0].integrated_loss_mm2,
              rep.items[0].integrated_loss_mm2, 1e-6);
  EXPECT_NEAR(rep_fsh.reference, 100.0 * std::pow(10.0, rep.reference / 20.0),
              1e-9);
}

TEST(IndicationsTest, RejectsBadInput) {
  const BeamSizer sizer(SelectDefectKernel(*BoxModel(), kTapedPlaneMm));
  Cscan c = SyntheticGrid(0.0, 1);
  IndicationOptions o;
  o.threshold_db = 0.0;
  EXPECT_THROW(FindIndications(c, sizer, o), InvalidArgument);
  o = {};
  o.reference = std::nan("");
  EXPECT_THROW(FindIndications(c, sizer, o), InvalidArgument);
  Cscan tof = c;
  tof.quantity = Quantity::kTimeOfFlightUs;
  EXPECT_THROW(FindIndications(tof, sizer), InvalidArgument);
  Cscan empty = c;
  for (double& v : empty.values) v = std::nan("");
  EXPECT_THROW(FindIndications(empty, sizer), InvalidArgument);
  c.values.pop_back();
  EXPECT_THROW(FindIndications(c, sizer), InvalidArgument);
}

}  // namespace
}  // namespace utcell::imaging
