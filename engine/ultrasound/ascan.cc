#include "engine/ultrasound/ascan.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "engine/geometry/errors.h"

namespace utcell::ultrasound {
namespace {

void CheckRange(const char* field, double value, double lo, double hi) {
  if (!(value >= lo && value <= hi)) {
    std::ostringstream msg;
    msg << field << " = " << value << " must lie in [" << lo << ", " << hi
        << "]";
    throw InvalidArgument(field, msg.str());
  }
}

// SplitMix64 finaliser: a bijective 64-bit mix, good enough as a counter-based
// generator (each output depends only on its counter).
inline std::uint64_t Mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// Approximately standard normal from one 64-bit word: the sum of its four
// 16-bit parts (Irwin–Hall, n = 4: exact mean and variance, tails cut at ±3.46
// σ), which is plenty for electronic noise and an order of magnitude cheaper
// than Box–Muller.
inline double Gaussian(std::uint64_t bits) {
  const double sum = static_cast<double>(bits & 0xffff) +
                     static_cast<double>((bits >> 16) & 0xffff) +
                     static_cast<double>((bits >> 32) & 0xffff) +
                     static_cast<double>(bits >> 48);
  constexpr double kMean = 2.0 * 65535.0;
  constexpr double kInvSigma = 1.0 / 37837.2;  // sqrt(4 (65536² − 1) / 12)
  return (sum - kMean) * kInvSigma;
}

double TemplateStep(const AscanSettings& s) {
  CheckRange("sample_rate_mhz", s.sample_rate_mhz, 1.0, 1000.0);
  // 16 template points per sample and at least 64 per period keep the
  // interpolation error far below one count.
  return 1.0 / (16.0 * s.sample_rate_mhz);
}

}  // namespace

double StartDelayForTimeOfFlightUs(double expected_tof_us,
                                   double pre_trigger_us) {
  if (!(pre_trigger_us >= 0.0)) {
    std::ostringstream msg;
    msg << "pre_trigger_us = " << pre_trigger_us << " must be >= 0";
    throw InvalidArgument("pre_trigger_us", msg.str());
  }
  return std::max(0.0, expected_tof_us - pre_trigger_us);
}

AscanSynthesizer::AscanSynthesizer(const AscanSettings& settings,
                                   const PulseSpec& pulse)
    : settings_(settings),
      pulse_(pulse,
             std::min(TemplateStep(settings),
                      0.015 / std::max(pulse.center_frequency_mhz, 0.1))) {
  CheckRange("gain_db", settings.gain_db, -20.0, 100.0);
  CheckRange("start_delay_us", settings.start_delay_us, 0.0, 1e6);
  CheckRange("noise_rms_counts", settings.noise_rms_counts, 0.0, 1e4);
  CheckRange("reference_fraction", settings.reference_fraction, 0.0, 100.0);
  if (settings.bits < 8 || settings.bits > 16) {
    std::ostringstream msg;
    msg << "bits = " << settings.bits << " must lie in [8, 16]";
    throw InvalidArgument("bits", msg.str());
  }
  const double samples =
      std::round(settings.record_length_us * settings.sample_rate_mhz);
  if (!(samples >= 1.0 && samples <= 1e6)) {
    std::ostringstream msg;
    msg << "record_length_us = " << settings.record_length_us << " gives "
        << samples << " samples at " << settings.sample_rate_mhz
        << " MHz; a record holds 1 to 1000000 samples";
    throw InvalidArgument("record_length_us", msg.str());
  }
  samples_ = static_cast<int>(samples);
  full_scale_ = (1 << (settings.bits - 1)) - 1;
  scale_ = settings.reference_fraction *
           std::pow(10.0, settings.gain_db / 20.0) * full_scale_;
}

AscanInfo AscanSynthesizer::Synthesize(std::span<const Arrival> arrivals,
                                       std::uint64_t ascan_index,
                                       std::span<std::int16_t> out) const {
  if (out.size() != static_cast<std::size_t>(samples_)) {
    std::ostringstream msg;
    msg << "out holds " << out.size() << " samples; the record has "
        << samples_;
    throw InvalidArgument("out", msg.str());
  }
  const double dt = 1.0 / settings_.sample_rate_mhz;
  const double t0 = settings_.start_delay_us;
  const double noise = settings_.noise_rms_counts;
  const std::uint64_t key = Mix(settings_.seed ^ Mix(ascan_index));
  const double hi = full_scale_;
  const double lo = -full_scale_ - 1.0;
  AscanInfo info;
  info.samples = samples_;

  // One pass: each sample is (noise + Σ pulses), rounded once. The arrivals'
  // constants are computed once per record, and an arrival is evaluated only
  // on the samples of its own support (widened by one sample for rounding;
  // outside it the template is exactly 0), within the union of the supports
  // (outside it no pulse is added). This gives the same samples as adding
  // every arrival at every sample of the union, at a fraction of the cost.
  auto finish = [&](int j, double value) {
    double v = std::floor(value + 0.5);
    if (v > hi || v < lo) {
      v = v > hi ? hi : lo;
    }
    out[j] = static_cast<std::int16_t>(v);
  };
  auto noise_at = [&](int j) {
    return noise == 0.0
               ? 0.0
               : noise * Gaussian(Mix(key + static_cast<std::uint64_t>(j)));
  };
  struct Prepared {
    double time_us, scaled, c, s;
    int begin, end;
  };
  constexpr std::size_t kMaxPrepared = 32;
  std::array<Prepared, kMaxPrepared> prepared;
  std::size_t count = 0;
  const double half = pulse_.half_width_us();
  int j_begin = samples_, j_end = 0;
  bool general = arrivals.size() > kMaxPrepared;
  for (const Arrival& a : arrivals) {
    const int b =
        std::max(0, static_cast<int>(std::ceil((a.time_us - half - t0) / dt)));
    const int e = std::min(
        samples_,
        static_cast<int>(std::floor((a.time_us + half - t0) / dt)) + 1);
    if (b < e) {
      j_begin = std::min(j_begin, b);
      j_end = std::max(j_end, e);
    }
    const double magnitude = std::abs(a.amplitude);
    if (general || magnitude == 0.0) continue;
    prepared[count++] = {a.time_us,
                         scale_ * magnitude,
                         a.amplitude.real() / magnitude,
                         a.amplitude.imag() / magnitude,
                         std::max(b - 1, 0),
                         std::min(e + 1, samples_)};
  }
  for (std::size_t k = 0; k < count; ++k) {
    prepared[k].begin = std::max(prepared[k].begin, j_begin);
    prepared[k].end = std::min(prepared[k].end, j_end);
  }
  for (int j = 0; j < samples_; ++j) {
    double value = noise_at(j);
    if (j >= j_begin && j < j_end) {
      const double t = t0 + j * dt;
      if (general) {
        for (const Arrival& a : arrivals) {
          const double magnitude = std::abs(a.amplitude);
          if (magnitude == 0.0) continue;
          const double c = a.amplitude.real() / magnitude;
          const double s = a.amplitude.imag() / magnitude;
          value += scale_ * magnitude * pulse_.Evaluate(t - a.time_us, c, s);
        }
      } else {
        for (std::size_t k = 0; k < count; ++k) {
          const Prepared& p = prepared[k];
          if (j < p.begin || j >= p.end) continue;
          value += p.scaled * pulse_.Evaluate(t - p.time_us, p.c, p.s);
        }
      }
    }
    finish(j, value);
  }
  // Saturation is judged on the final samples: a sample at a rail is saturated.
  info.min_count = out.empty() ? 0 : out[0];
  info.max_count = info.min_count;
  for (std::int16_t v : out) {
    info.min_count = std::min(info.min_count, v);
    info.max_count = std::max(info.max_count, v);
    if (v >= full_scale_ || v <= -full_scale_ - 1) ++info.saturated_samples;
  }
  info.saturated = info.saturated_samples > 0;
  return info;
}

}  // namespace utcell::ultrasound
