#include "engine/ultrasound/ascan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <span>
#include <vector>

#include "engine/core/errors.h"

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

// The straightforward reference: at every sample, the analytic pulse of
// every arrival, summed, rounded half up and clamped to the rails.
std::vector<double> ReferenceSum(const AscanSettings& s, const PulseSpec& pulse,
                                 std::span<const Arrival> arrivals) {
  const int bits = s.bits;
  const double full = (1 << (bits - 1)) - 1;
  const double scale =
      s.reference_fraction * std::pow(10.0, s.gain_db / 20.0) * full;
  const int n =
      static_cast<int>(std::round(s.record_length_us * s.sample_rate_mhz));
  std::vector<double> v(n, 0.0);
  for (int j = 0; j < n; ++j) {
    const double t = s.start_delay_us + j / s.sample_rate_mhz;
    for (const Arrival& a : arrivals) {
      v[j] += scale * std::abs(a.amplitude) *
              PulseValue(pulse, t - a.time_us, std::arg(a.amplitude));
    }
  }
  return v;
}

std::int16_t RoundToCounts(double v, int bits) {
  const double full = (1 << (bits - 1)) - 1;
  return static_cast<std::int16_t>(
      std::clamp(std::floor(v + 0.5), -full - 1.0, full));
}

// Pulses against the analytic reference (noise off): every sample within one
// count, at sample rates that give K = 16 and K > 16 table phases, with few
// arrivals (prepared once per record) and many (prepared per block), records
// longer than a block, and arrivals cut by the record's ends.
TEST(AscanTest, PulsesMatchTheAnalyticReferenceToOneCount) {
  struct Case {
    double rate_mhz, length_us;
    int phases;
  };
  const PulseSpec pulse{2.25, 0.6};
  std::mt19937 rng(3);
  for (const Case c :
       {Case{50.0, 20.0, 16}, Case{100.0, 10.0, 16}, Case{250.0, 12.0, 16},
        Case{5.0, 40.0, 113}, Case{100.0, 25.01, 16}}) {
    AscanSettings s;
    s.gain_db = 12.0;
    s.sample_rate_mhz = c.rate_mhz;
    s.record_length_us = c.length_us;
    s.start_delay_us = 80.0;
    s.noise_rms_counts = 0.0;
    const AscanSynthesizer synth(s, pulse);
    EXPECT_EQ(synth.table_phases(), c.phases);
    std::uniform_real_distribution<double> time(78.0, 82.0 + c.length_us),
        amp(-0.5, 0.5);
    for (int count : {1, 3, 8, 40}) {
      std::vector<Arrival> arrivals;
      for (int k = 0; k < count; ++k)
        arrivals.push_back({time(rng), {amp(rng), amp(rng)}});
      std::vector<std::int16_t> out(synth.samples());
      synth.Synthesize(arrivals, 5, out);
      const std::vector<double> ref = ReferenceSum(s, pulse, arrivals);
      int exact = 0;
      for (int j = 0; j < synth.samples(); ++j) {
        const int expected = RoundToCounts(ref[j], s.bits);
        ASSERT_LE(std::abs(out[j] - expected), 1)
            << c.rate_mhz << " MHz, " << count << " arrivals, sample " << j
            << ": reference " << ref[j];
        exact += out[j] == expected;
      }
      // One-count differences only where the reference lies next to a half.
      EXPECT_GE(exact, 0.97 * synth.samples()) << c.rate_mhz << " " << count;
    }
  }
}

// The same against the table the synthesizer samples (PulseTemplate at the
// same spacing, evaluated at every sample): equal to the count wherever the
// arrival is above kNegligibleCounts.
TEST(AscanTest, PulsesMatchThePulseTemplateSampleBySample) {
  AscanSettings s;
  s.gain_db = 12.0;
  s.sample_rate_mhz = 50.0;
  s.record_length_us = 20.0;
  s.start_delay_us = 80.0;
  s.noise_rms_counts = 0.0;
  const PulseSpec pulse{2.25, 0.6};
  const AscanSynthesizer synth(s, pulse);
  const PulseTemplate tmpl(pulse, 1.0 / (16.0 * s.sample_rate_mhz));
  const double scale = s.reference_fraction * std::pow(10.0, s.gain_db / 20.0) *
                       synth.full_scale_counts();
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> time(78.0, 102.0), amp(-0.5, 0.5);
  int differ = 0, total = 0;
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Arrival> arrivals;
    for (int k = 0; k < 3; ++k)
      arrivals.push_back({time(rng), {amp(rng), amp(rng)}});
    std::vector<std::int16_t> out(synth.samples());
    synth.Synthesize(arrivals, trial, out);
    for (int j = 0; j < synth.samples(); ++j) {
      const double t = s.start_delay_us + j / s.sample_rate_mhz;
      double v = 0.0;
      for (const Arrival& a : arrivals) {
        const double m = std::abs(a.amplitude);
        v += scale * m *
             tmpl.Evaluate(t - a.time_us, a.amplitude.real() / m,
                           a.amplitude.imag() / m);
      }
      const int expected = RoundToCounts(v, s.bits);
      ASSERT_LE(std::abs(out[j] - expected), 1) << "sample " << j;
      differ += out[j] != expected;
      ++total;
    }
  }
  // Only a value within 3 · kNegligibleCounts of a half can round the other
  // way: a handful in 50 000.
  EXPECT_LE(differ, total / 1000);
}

TEST(AscanTest, NegligibleAndOutOfRecordArrivalsAddNothing) {
  AscanSettings s = Settings();
  s.noise_rms_counts = 0.0;
  const AscanSynthesizer synth(s, kPulse);
  std::vector<std::int16_t> out(synth.samples(), 7);
  const double scale = s.reference_fraction * synth.full_scale_counts();
  const Arrival arrivals[] = {
      {85.0, 0.5 * AscanSynthesizer::kNegligibleCounts / scale},  // too weak
      {60.0, 1.0},   // long before the record (80–90 µs)
      {120.0, 1.0},  // long after it
      {85.0, std::numeric_limits<double>::quiet_NaN()}};
  const AscanInfo info = synth.Synthesize(arrivals, 0, out);
  EXPECT_TRUE(
      std::all_of(out.begin(), out.end(), [](auto v) { return v == 0; }));
  EXPECT_EQ(info.min_count, 0);
  EXPECT_EQ(info.max_count, 0);
}

// --- Noise --------------------------------------------------------------

double Phi(double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); }

// The deviate of bits b is the normal quantile of p = (b + 1/2) / 2^32: over
// 2^20 stratified inputs Φ(x) equals p within 2e-6 (the table's linear
// interpolation) and within 0.6 % of p in the lower tail (p < 1/256), and for
// p < 2^-16 to 1e-9 relative (solved exactly); it rises with the bits and is
// odd about the middle.
TEST(AscanNoiseTest, DeviateIsTheNormalQuantileOfTheBits) {
  double previous = -1e9, worst = 0.0, worst_tail = 0.0;
  for (std::uint64_t k = 0; k < (1u << 20); ++k) {
    const auto bits =
        static_cast<std::uint32_t>(k << 12 | (k * 2654435761u) % 4096);
    const double p = (bits + 0.5) / 4294967296.0;
    const double x = StandardNormalFromBits(bits);
    ASSERT_GT(x, previous) << bits;
    previous = x;
    worst = std::max(worst, std::abs(Phi(x) - p));
    if (p < 1.0 / 256)
      worst_tail = std::max(worst_tail, std::abs(Phi(x) / p - 1));
    ASSERT_NEAR(StandardNormalFromBits(~bits), -x, 1e-6) << bits;
  }
  EXPECT_LT(worst, 2e-6);
  EXPECT_LT(worst_tail, 0.006);
  for (std::uint32_t bits : {0u, 1u, 77u, 40000u, (1u << 16) - 1}) {
    const double p = (bits + 0.5) / 4294967296.0;
    EXPECT_NEAR(Phi(StandardNormalFromBits(bits)) / p, 1.0, 1e-9) << bits;
    EXPECT_NEAR(StandardNormalFromBits(~bits), -StandardNormalFromBits(bits),
                1e-12);
  }
  // The bounds: p = 2^-33 at the extremes.
  EXPECT_NEAR(StandardNormalFromBits(0), -6.338, 0.001);
  EXPECT_NEAR(StandardNormalFromBits(~0u), 6.338, 0.001);
  EXPECT_NEAR(StandardNormalFromBits(1u << 31), 0.0, 1e-9);
}

AscanSettings NoiseSettings(double rms, int samples) {
  AscanSettings s;
  s.sample_rate_mhz = 100.0;
  s.record_length_us = samples / 100.0;
  s.bits = 16;
  s.noise_rms_counts = rms;
  s.seed = 2024;
  return s;
}

// Each sample's noise is noise_rms_counts · StandardNormalFromBits of its
// AscanNoiseBits, whatever the record length (groups of four, pairs and a
// last odd sample) and wherever the edge cells fall (about 1 sample in 128;
// a group with one goes through the scalar path). Rounded as Synthesize
// documents, on x − lo + 1/2 with lo the negative rail.
TEST(AscanNoiseTest, EachSampleIsTheDeviateOfItsBits) {
  const double rms = 3000.0;
  int edge_samples = 0;
  for (const int samples : {1000, 1001, 263, 258, 3, 1}) {
    const AscanSettings settings = NoiseSettings(rms, samples);
    const AscanSynthesizer synth(settings, kPulse);
    ASSERT_EQ(synth.samples(), samples);
    const double lo = -synth.full_scale_counts() - 1.0;
    std::vector<std::int16_t> out(synth.samples());
    for (std::uint64_t r = 0; r < 40; ++r) {
      synth.Synthesize({}, r, out);
      for (int j = 0; j < samples; ++j) {
        const std::uint32_t bits =
            AscanNoiseBits(settings.seed, r, static_cast<std::uint64_t>(j));
        const std::uint32_t cell = bits >> 20;
        edge_samples += cell < 16 || cell >= 4096 - 16;
        const double x = rms * StandardNormalFromBits(bits);
        const auto want = static_cast<std::int16_t>(
            static_cast<int>(std::floor(x + (0.5 - lo))) +
            static_cast<int>(lo));
        ASSERT_EQ(out[j], want)
            << "record " << r << " sample " << j << " of " << samples;
      }
    }
  }
  EXPECT_GT(edge_samples, 100);
}

// 2·10⁶ samples of noise alone at 1000 counts rms (rounding adds 1/12 count²,
// negligible): mean, rms, the fractions within ±1σ, ±2σ, ±3σ and beyond 4σ,
// and the kurtosis of a normal distribution (Irwin–Hall sums or a
// truncated tail would fail the kurtosis and 4σ checks).
TEST(AscanNoiseTest, NoiseIsGaussianWithTheRequestedRms) {
  const double rms = 1000.0;
  const AscanSynthesizer synth(NoiseSettings(rms, 1000), kPulse);
  std::vector<std::int16_t> out(synth.samples());
  double s1 = 0.0, s2 = 0.0, s4 = 0.0;
  std::array<double, 4> within{};
  double beyond4 = 0.0;
  const int records = 2000;
  for (int r = 0; r < records; ++r) {
    const AscanInfo info = synth.Synthesize({}, r, out);
    ASSERT_FALSE(info.saturated);
    for (const std::int16_t v : out) {
      const double x = v / rms;
      s1 += x;
      s2 += x * x;
      s4 += x * x * x * x;
      for (int k = 1; k <= 3; ++k) within[k] += std::abs(x) < k;
      beyond4 += std::abs(x) > 4.0;
    }
  }
  const double n = records * 1000.0;
  const double mean = s1 / n;
  const double var = s2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(std::sqrt(var), 1.0, 0.004);  // 5 σ of the estimate
  EXPECT_NEAR(within[1] / n, 0.682689, 0.0017);
  EXPECT_NEAR(within[2] / n, 0.954500, 0.0008);
  EXPECT_NEAR(within[3] / n, 0.997300, 0.00020);
  EXPECT_NEAR(beyond4 / n, 6.334e-5, 3.0e-5);
  EXPECT_NEAR(s4 / n / (var * var), 3.0, 0.03);  // sd ≈ 0.005
}

// Correlation coefficients, with noise alone: adjacent samples (both those
// that share a generator word, 2m and 2m + 1, and those that do not), the
// same sample of consecutive records, and records of consecutive seeds.
TEST(AscanNoiseTest, NoCorrelationBetweenSamplesOrRecords) {
  const int samples = 1000, records = 1000;
  const AscanSynthesizer synth(NoiseSettings(1000.0, samples), kPulse);
  AscanSettings other_seed = NoiseSettings(1000.0, samples);
  other_seed.seed += 1;
  const AscanSynthesizer synth2(other_seed, kPulse);
  std::vector<std::int16_t> a(samples), b(samples), c(samples);
  double same_word = 0.0, next_word = 0.0, next_record = 0.0, next_seed = 0.0,
         sq = 0.0;
  synth.Synthesize({}, 0, b);
  for (int r = 1; r <= records; ++r) {
    std::swap(a, b);
    synth.Synthesize({}, r, b);
    synth2.Synthesize({}, r, c);
    for (int j = 0; j < samples; ++j) {
      const double x = a[j] / 1000.0;
      sq += x * x;
      if (j + 1 < samples)
        (j % 2 == 0 ? same_word : next_word) += x * a[j + 1] / 1000.0;
      next_record += x * b[j] / 1000.0;
      next_seed += x * c[j] / 1000.0;
    }
  }
  const double n = static_cast<double>(samples) * records;
  const double tol = 5.0 / std::sqrt(n / 2);  // 5 σ of a correlation estimate
  EXPECT_NEAR(same_word / (sq / 2), 0.0, tol);
  EXPECT_NEAR(next_word / (sq / 2), 0.0, tol);
  EXPECT_NEAR(next_record / sq, 0.0, tol);
  EXPECT_NEAR(next_seed / sq, 0.0, tol);
}

// A record's samples depend only on (seed, index, j): the same in any order
// of indices, after other synthesizers ran, and the same prefix whatever the
// record length (odd lengths and several blocks included).
TEST(AscanNoiseTest, DeterministicPerIndexInAnyOrder) {
  const AscanSynthesizer synth(NoiseSettings(5.0, 1001), kPulse);
  const AscanSynthesizer longer(NoiseSettings(5.0, 2600), kPulse);
  const Arrival arrival{5.0, 0.2};
  std::vector<std::vector<std::int16_t>> forward(
      40, std::vector<std::int16_t>(1001));
  for (int i = 0; i < 40; ++i)
    synth.Synthesize({&arrival, 1}, 1000 + i, forward[i]);
  std::vector<int> order(40);
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), std::mt19937(9));
  std::vector<std::int16_t> out(1001), long_out(2600);
  for (int i : order) {
    longer.Synthesize({}, 1000 + i, long_out);
    synth.Synthesize({&arrival, 1}, 1000 + i, out);
    ASSERT_EQ(out, forward[i]) << i;
  }
  // Noise alone: the prefix of a longer record.
  const AscanSynthesizer quiet(NoiseSettings(5.0, 1001), kPulse);
  quiet.Synthesize({}, 1003, out);
  longer.Synthesize({}, 1003, long_out);
  EXPECT_TRUE(std::equal(out.begin(), out.end(), long_out.begin()));
  EXPECT_NE(forward[0], forward[1]);
}

// Noise and pulse add: the noisy record minus the noise alone is the
// noiseless record, within the two roundings.
TEST(AscanNoiseTest, NoiseAddsToThePulse) {
  AscanSettings s = Settings();
  s.noise_rms_counts = 20.0;
  AscanSettings quiet = s;
  quiet.noise_rms_counts = 0.0;
  const AscanSynthesizer noisy(s, kPulse), clean(quiet, kPulse);
  const Arrival arrivals[] = {{83.0, {0.3, 0.4}}, {87.5, 0.05}};
  std::vector<std::int16_t> both(1000), noise(1000), pulse(1000);
  noisy.Synthesize(arrivals, 11, both);
  noisy.Synthesize({}, 11, noise);
  clean.Synthesize(arrivals, 11, pulse);
  for (int j = 0; j < 1000; ++j) {
    ASSERT_LE(std::abs(both[j] - noise[j] - pulse[j]), 1) << j;
  }
}

// Saturation: the count is that of the samples at a rail, exactly, with a
// pulse that clips (samples far beyond a rail must be at it, samples well
// inside must not) and with noise alone (the fraction beyond ±2.047σ).
TEST(AscanTest, SaturationCountsAreExact) {
  AscanSettings s = Settings();
  s.noise_rms_counts = 0.0;
  s.gain_db = 26.0;
  const AscanSynthesizer synth(s, kPulse);
  const Arrival arrival{83.0, {0.6, -0.5}};
  std::vector<std::int16_t> out(synth.samples());
  const AscanInfo info = synth.Synthesize({&arrival, 1}, 0, out);
  const std::vector<double> ref = ReferenceSum(s, kPulse, {&arrival, 1});
  int at_rails = 0, sure = 0, maybe = 0;
  for (int j = 0; j < synth.samples(); ++j) {
    at_rails += out[j] == 2047 || out[j] == -2048;
    if (ref[j] > 2048.0) {
      EXPECT_EQ(out[j], 2047) << j;
    }
    if (ref[j] < -2049.0) {
      EXPECT_EQ(out[j], -2048) << j;
    }
    if (ref[j] < 2045.0 && ref[j] > -2046.0) {
      EXPECT_LT(std::abs(out[j]), 2047) << j;
    }
    sure += ref[j] > 2048.0 || ref[j] < -2049.0;
    maybe += std::abs(ref[j]) > 2045.0;
  }
  EXPECT_EQ(info.saturated_samples, at_rails);
  EXPECT_GE(info.saturated_samples, sure);
  EXPECT_LE(info.saturated_samples, maybe);
  EXPECT_GT(sure, 20);
  EXPECT_TRUE(info.saturated);
  EXPECT_EQ(info.max_count, 2047);
  EXPECT_EQ(info.min_count, -2048);

  AscanSettings n = Settings();
  n.noise_rms_counts = 1000.0;  // rails at 2.047 σ and 2.048 σ
  const AscanSynthesizer noisy(n, kPulse);
  double total = 0.0;
  for (int r = 0; r < 200; ++r) {
    const AscanInfo ni = noisy.Synthesize({}, r, out);
    const auto rails = std::count_if(
        out.begin(), out.end(), [](auto v) { return v == 2047 || v == -2048; });
    ASSERT_EQ(ni.saturated_samples, rails);
    ASSERT_EQ(ni.min_count, *std::min_element(out.begin(), out.end()));
    ASSERT_EQ(ni.max_count, *std::max_element(out.begin(), out.end()));
    total += rails;
  }
  const double p = 1.0 - Phi(2.0465) + Phi(-2.0475);  // beyond rail − 1/2
  EXPECT_NEAR(total / (200.0 * 1000.0), p, 5.0 * std::sqrt(p / 200000.0));
}

}  // namespace
}  // namespace utcell::ultrasound
