#include "engine/imaging/gate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <cstdint>
#include <cstdlib>
#include <random>
#include <vector>

#include "engine/core/errors.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/materials.h"
#include "engine/ultrasound/pulse.h"
#include "engine/ultrasound/transmission.h"

namespace utcell::imaging {
namespace {

TEST(GateTest, ParabolicPeakIsRefinedExactly) {
  // |s| samples on the parabola 1000 − 40 (j − 10.3)²: vertex at 10.3.
  std::vector<std::int16_t> s(30, 0);
  for (int j = 5; j <= 15; ++j) {
    s[j] = static_cast<std::int16_t>(
        std::lround(-(1000.0 - 40.0 * (j - 10.3) * (j - 10.3))));
  }
  const AscanView view{s, 2.0, 10.0, 2047};
  Gate gate{2.0, 2.9, 10.0};
  const GateResult r = ApplyGate(gate, view, 1000.0);
  ASSERT_TRUE(r.in_record);
  EXPECT_EQ(r.peak_index, 10);
  EXPECT_NEAR(r.tof_us, 2.0 + 10.3 / 10.0, 2e-3);
  EXPECT_NEAR(r.peak_counts, 1000.0, 1.0);
  EXPECT_NEAR(r.amplitude_percent_fsh, 100.0 * 1000.0 / 2047, 0.05);
  EXPECT_NEAR(r.amplitude_db, 0.0, 0.01);
  EXPECT_TRUE(r.crossed);
  EXPECT_FALSE(r.saturated);
  // The gate decides which samples count: one ending at sample 8 peaks on
  // its edge, where no parabola is fitted.
  gate.length_us = 0.8;
  const GateResult edge = ApplyGate(gate, view, 1000.0);
  EXPECT_EQ(edge.peak_index, 8);
  EXPECT_NEAR(edge.tof_us, 2.8, 1e-12);
  EXPECT_EQ(edge.peak_counts, std::abs(s[8]));
}

TEST(GateTest, SynthesisedPulseGivesItsAmplitudeAndArrival) {
  // The digitizer's own synthesis at 50 MS/s: one arrival of known amplitude
  // and time; over random arrival times (fixed seed) the refined time of
  // flight is within 3 ns (a sample is 20 ns) and the amplitude within 1 %.
  const ultrasound::PulseSpec pulse{2.25, 0.6};
  ultrasound::AscanSettings as;
  as.sample_rate_mhz = 50.0;
  as.record_length_us = 10.0;
  as.start_delay_us = 80.0;
  as.noise_rms_counts = 0.0;
  as.gain_db = 20.0;
  const ultrasound::AscanSynthesizer synth(as, pulse);
  std::vector<std::int16_t> buf(synth.samples());
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> t_dist(83.0, 86.0), a_dist(0.2, 0.9);
  double worst_dt = 0.0, worst_a = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const double t0 = t_dist(rng);
    const double a = a_dist(rng);
    const ultrasound::Arrival arrival{t0, std::complex<double>(a, 0.0)};
    synth.Synthesize({&arrival, 1}, trial, buf);
    const Gate gate = CenteredGate(
        84.5, 2.0 * ultrasound::EnvelopeDuration6dbUs(pulse), 1.6, 5.0);
    const AscanView view{buf, as.start_delay_us, as.sample_rate_mhz,
                         synth.full_scale_counts()};
    const GateResult r = ApplyGate(gate, view, synth.full_scale_counts());
    ASSERT_TRUE(r.in_record);
    // reference_fraction · 10^(gain/20) · |A| of full scale.
    const double expected = 100.0 * 0.1 * 10.0 * a;
    worst_dt = std::max(worst_dt, std::abs(r.tof_us - t0));
    worst_a =
        std::max(worst_a, std::abs(r.amplitude_percent_fsh / expected - 1));
    EXPECT_TRUE(r.crossed);
    EXPECT_NEAR(r.amplitude_db, 20.0 * std::log10(expected / 100.0), 0.1);
  }
  EXPECT_LT(worst_dt, 0.003);
  EXPECT_LT(worst_a, 0.01);
}

TEST(GateTest, ThresholdSaturationAndRecordOverlap) {
  std::vector<std::int16_t> s(100, 3);
  s[40] = -150;  // 7.3 % FSH of 2047
  const AscanView view{s, 0.0, 100.0, 2047};
  const GateResult below = ApplyGate({0.1, 0.5, 10.0}, view, 2047.0);
  EXPECT_FALSE(below.crossed);
  EXPECT_NEAR(below.amplitude_percent_fsh, 100.0 * 150 / 2047, 0.5);
  EXPECT_TRUE(ApplyGate({0.1, 0.5, 5.0}, view, 2047.0).crossed);
  // A gate that misses the pulse sees only the noise floor.
  const GateResult miss = ApplyGate({0.5, 0.3, 5.0}, view, 2047.0);
  EXPECT_NEAR(miss.peak_counts, 3.0, 1e-12);
  EXPECT_FALSE(miss.crossed);
  // Past the record: nothing measured, never crossed, no sample read.
  const GateResult out = ApplyGate({2.0, 1.0, 0.0}, view, 2047.0);
  EXPECT_EQ(GateSamplesOf({2.0, 1.0, 0.0}, 0.0, 100.0, s.size()).count, 0u);
  EXPECT_FALSE(out.in_record);
  EXPECT_FALSE(out.crossed);
  EXPECT_TRUE(std::isnan(out.tof_us));
  // Saturated: the rail is reported, the amplitude stays at 100 %.
  s[41] = -2048;
  s[42] = -2048;
  const GateResult sat = ApplyGate({0.1, 0.5, 10.0}, view, 2047.0);
  EXPECT_TRUE(sat.saturated);
  EXPECT_GE(sat.amplitude_percent_fsh, 100.0);
  EXPECT_EQ(sat.peak_index, 41);
  // An all-zero gate has a finite dB value (floored at half a count).
  std::vector<std::int16_t> zeros(50, 0);
  const GateResult z =
      ApplyGate({0.0, 0.4, 10.0}, AscanView{zeros, 0.0, 100.0, 2047}, 2047.0);
  EXPECT_NEAR(z.amplitude_db, 20.0 * std::log10(0.5 / 2047.0), 1e-9);
}

// The peak is the first sample of the largest |s| in the gate, and a sample
// on either rail saturates it, as a scan that keeps the first strictly larger
// magnitude finds them: on random records with ties, both signs of the same
// magnitude, the rails (−2048 is |s| = 2048) and gates of every width from
// one sample, at both ends of the record.
TEST(GateTest, PeakIsTheFirstLargestMagnitudeAsAScanFindsIt) {
  std::mt19937 rng(30);
  const int fsc = 2047;
  for (int trial = 0; trial < 3000; ++trial) {
    const int n = 1 + static_cast<int>(rng() % 200);
    const int spread = 1 + static_cast<int>(rng() % 2049);
    std::vector<std::int16_t> s(n);
    for (auto& v : s) {
      v = static_cast<std::int16_t>(static_cast<int>(rng() % (2 * spread + 1)) -
                                    spread);
      if (rng() % 50 == 0) v = rng() % 2 ? 2047 : -2048;
    }
    const double rate = 10.0;  // one sample every 0.1 µs
    const int first = static_cast<int>(rng() % n);
    const int last = first + static_cast<int>(rng() % (n - first));
    const Gate gate{first / rate, (last - first) / rate + 0.01, 50.0};
    const GateResult g = ApplyGate(gate, AscanView{s, 0.0, rate, fsc}, fsc);
    ASSERT_TRUE(g.in_record);
    int peak = first, peak_abs = -1;
    bool saturated = false;
    for (int j = first; j <= last; ++j) {
      const int a = std::abs(static_cast<int>(s[j]));
      if (s[j] >= fsc || s[j] <= -fsc - 1) saturated = true;
      if (a > peak_abs) {
        peak_abs = a;
        peak = j;
      }
    }
    ASSERT_EQ(g.peak_index, peak) << trial;
    ASSERT_EQ(g.saturated, saturated) << trial;
    // The samples it reads.
    const GateSamples read = GateSamplesOf(gate, 0.0, rate, s.size());
    ASSERT_EQ(read.first, static_cast<std::size_t>(first)) << trial;
    ASSERT_EQ(read.count, static_cast<std::size_t>(last - first + 1)) << trial;
  }
}

TEST(GateTest, CenteredGateHoldsTheDirectPulseAndNotTheFirstEcho) {
  // Seed 000's box wall: 61 + 12 PMMA + 61 mm. The first reverberation
  // arrives 2d/c = 8.9 µs after the direct pulse; the default gate (pulse
  // length twice the −6 dB envelope, ±1 µs tolerance) ends long before.
  const auto water = *ultrasound::FindMaterial("water");
  const auto pmma = *ultrasound::FindMaterial("pmma");
  const double tof =
      ultrasound::TimeOfFlightUs({61.0, 12.0, 61.0}, water, pmma);
  const ultrasound::PulseSpec pulse{2.25, 0.6};
  const double len = 2.0 * ultrasound::EnvelopeDuration6dbUs(pulse);
  const Gate g = CenteredGate(tof, len);
  EXPECT_NEAR(g.start_us + 0.5 * g.length_us, tof, 1e-12);
  EXPECT_NEAR(g.length_us, 2.0 * (len + 1.0), 1e-12);
  EXPECT_LT(g.start_us + g.length_us,
            tof + 2.0 * 12.0 / pmma.velocity_mm_per_us());
  EXPECT_GT(g.start_us, tof - 0.5 * 2.0 * 12.0 / pmma.velocity_mm_per_us());
  // Never before the pulser fires.
  EXPECT_EQ(CenteredGate(0.5, 1.0).start_us, 0.0);
  EXPECT_THROW(CenteredGate(-1.0, 1.0), InvalidArgument);
  EXPECT_THROW(CenteredGate(10.0, 0.0), InvalidArgument);
  EXPECT_THROW(CenteredGate(10.0, 1.0, -1.0), InvalidArgument);
  EXPECT_THROW(CenteredGate(10.0, 1.0, 1.0, 120.0), InvalidArgument);
  std::vector<std::int16_t> s(10, 0);
  EXPECT_THROW(ApplyGate({0, 1, 10}, AscanView{s, 0, 100, 2047}, 0.0),
               InvalidArgument);
  EXPECT_THROW(ApplyGate({0, 0, 10}, AscanView{s, 0, 100, 2047}, 1.0),
               InvalidArgument);
  EXPECT_THROW(ApplyGate({0, 1, 10}, AscanView{s, 0, 0, 2047}, 1.0),
               InvalidArgument);
  EXPECT_THROW(ApplyGate({0, 1, 10}, AscanView{s, 0, 100, 0}, 1.0),
               InvalidArgument);
}

}  // namespace
}  // namespace utcell::imaging
