#include "engine/ultrasound/ascan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "engine/geometry/errors.h"

namespace utcell::ultrasound {
namespace {

const PulseSpec kPulse{2.25, 0.6};

AscanSettings Settings() {
  AscanSettings s;
  s.sample_rate_mhz = 100.0;
  s.record_length_us = 10.0;
  s.start_delay_us = 80.0;
  s.reference_fraction = 0.5;
  s.noise_rms_counts = 2.0;
  s.seed = 42;
  return s;
}

TEST(AscanTest, SizeAndStartDelay) {
  const AscanSynthesizer synth(Settings(), kPulse);
  EXPECT_EQ(synth.samples(), 1000);
  EXPECT_EQ(synth.full_scale_counts(), 2047);
  EXPECT_DOUBLE_EQ(StartDelayForTimeOfFlightUs(86.9, 2.0), 84.9);
  EXPECT_DOUBLE_EQ(StartDelayForTimeOfFlightUs(1.0, 2.0), 0.0);
  EXPECT_THROW(StartDelayForTimeOfFlightUs(1.0, -1.0), InvalidArgument);
}

TEST(AscanTest, PulseLandsAtItsTimeWithItsAmplitude) {
  AscanSettings s = Settings();
  s.noise_rms_counts = 0.0;
  s.gain_db = 6.0;
  const AscanSynthesizer synth(s, kPulse);
  std::vector<std::int16_t> out(synth.samples());
  const Arrival arrival{83.0, 0.8};
  const auto info = synth.Synthesize({&arrival, 1}, 0, out);
  EXPECT_FALSE(info.saturated);
  const auto peak = std::max_element(out.begin(), out.end());
  EXPECT_EQ(peak - out.begin(), 300);  // (83 − 80) µs · 100 MHz
  const double expected = 0.8 * 0.5 * std::pow(10.0, 6.0 / 20.0) * 2047;
  EXPECT_NEAR(*peak, expected, 1.0);
  EXPECT_EQ(info.max_count, *peak);
  // Far from the pulse there is nothing without noise.
  EXPECT_EQ(out[0], 0);
  EXPECT_EQ(out[999], 0);
  // Samples follow the analytic pulse within rounding.
  for (int j = 250; j < 350; ++j) {
    const double t = 80.0 + j * 0.01 - 83.0;
    EXPECT_NEAR(out[j], expected * PulseValue(kPulse, t), 0.51);
  }
}

TEST(AscanTest, PhaseRotatesTheCarrier) {
  AscanSettings s = Settings();
  s.noise_rms_counts = 0.0;
  const AscanSynthesizer synth(s, kPulse);
  std::vector<std::int16_t> out(synth.samples());
  const Arrival arrival{83.0, std::polar(0.5, 1.0)};
  synth.Synthesize({&arrival, 1}, 0, out);
  const double scale = 0.5 * 0.5 * 2047;
  for (int j = 280; j < 320; ++j) {
    EXPECT_NEAR(out[j], scale * PulseValue(kPulse, 80.0 + j * 0.01 - 83.0, 1.0),
                0.51);
  }
}

TEST(AscanTest, DeterministicNoise) {
  const AscanSynthesizer synth(Settings(), kPulse);
  const Arrival arrival{85.0, 0.3};
  std::vector<std::int16_t> a(1000), b(1000), c(1000), d(1000);
  synth.Synthesize({&arrival, 1}, 7, a);
  synth.Synthesize({&arrival, 1}, 3, c);  // other index in between: no state
  synth.Synthesize({&arrival, 1}, 7, b);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  AscanSettings other = Settings();
  other.seed = 43;
  AscanSynthesizer(other, kPulse).Synthesize({&arrival, 1}, 7, d);
  EXPECT_NE(a, d);
}

TEST(AscanTest, NoiseHasTheRequestedRms) {
  AscanSettings s = Settings();
  s.noise_rms_counts = 10.0;
  const AscanSynthesizer synth(s, kPulse);
  std::vector<std::int16_t> out(synth.samples());
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  for (std::uint64_t index = 0; index < 50; ++index) {
    synth.Synthesize({}, index, out);
    for (auto v : out) {
      sum += v;
      sum2 += double(v) * v;
      ++n;
    }
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 0.0, 0.2);
  // Rounding adds 1/12 count² of variance.
  EXPECT_NEAR(std::sqrt(sum2 / n - mean * mean), std::sqrt(100.0 + 1.0 / 12),
              0.15);
}

TEST(AscanTest, SaturationIsFlagged) {
  AscanSettings s = Settings();
  s.gain_db = 20.0;
  const AscanSynthesizer synth(s, kPulse);
  std::vector<std::int16_t> out(synth.samples());
  const Arrival arrival{83.0, 1.0};
  const auto info = synth.Synthesize({&arrival, 1}, 0, out);
  EXPECT_TRUE(info.saturated);
  EXPECT_GT(info.saturated_samples, 0);
  EXPECT_EQ(info.max_count, 2047);
  EXPECT_EQ(info.min_count, -2048);
  s.gain_db = 0.0;
  const auto ok = AscanSynthesizer(s, kPulse).Synthesize({&arrival, 1}, 0, out);
  EXPECT_FALSE(ok.saturated);
  EXPECT_EQ(ok.saturated_samples, 0);
}

TEST(AscanTest, Validation) {
  AscanSettings s = Settings();
  s.bits = 20;
  EXPECT_THROW(AscanSynthesizer(s, kPulse), InvalidArgument);
  s = Settings();
  s.sample_rate_mhz = 0.0;
  EXPECT_THROW(AscanSynthesizer(s, kPulse), InvalidArgument);
  s = Settings();
  s.record_length_us = 0.0;
  EXPECT_THROW(AscanSynthesizer(s, kPulse), InvalidArgument);
  const AscanSynthesizer synth(Settings(), kPulse);
  std::vector<std::int16_t> wrong(10);
  EXPECT_THROW(synth.Synthesize({}, 0, wrong), InvalidArgument);
}

// The single-pass synthesis against the direct sum Σ scale |A| s(t − t_k)
// at every sample (noise off, so the comparison is exact), with few arrivals
// (prepared path) and many (general path).
TEST(AscanTest, SinglePassEqualsDirectSum) {
  AscanSettings s;
  s.gain_db = 12.0;
  s.sample_rate_mhz = 50.0;
  s.record_length_us = 20.0;
  s.start_delay_us = 80.0;
  s.noise_rms_counts = 0.0;
  const PulseSpec pulse{2.25, 0.6};
  const AscanSynthesizer synth(s, pulse);
  const PulseTemplate tmpl(pulse, std::min(1.0 / (16.0 * s.sample_rate_mhz),
                                           0.015 / pulse.center_frequency_mhz));
  const double scale = s.reference_fraction * std::pow(10.0, s.gain_db / 20.0) *
                       synth.full_scale_counts();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> time(78.0, 102.0), amp(-0.5, 0.5);
  for (int count : {1, 3, 8, 40}) {
    std::vector<Arrival> arrivals;
    for (int k = 0; k < count; ++k)
      arrivals.push_back({time(rng), {amp(rng), amp(rng)}});
    std::vector<std::int16_t> out(synth.samples());
    synth.Synthesize(arrivals, 5, out);
    for (int j = 0; j < synth.samples(); ++j) {
      const double t = s.start_delay_us + j / s.sample_rate_mhz;
      double v = 0.0;
      for (const Arrival& a : arrivals) {
        const double m = std::abs(a.amplitude);
        v += scale * m *
             tmpl.Evaluate(t - a.time_us, a.amplitude.real() / m,
                           a.amplitude.imag() / m);
      }
      v = std::clamp(std::floor(v + 0.5), -2048.0, 2047.0);
      ASSERT_EQ(out[j], static_cast<std::int16_t>(v))
          << count << " arrivals, sample " << j;
    }
  }
}

}  // namespace
}  // namespace utcell::ultrasound
