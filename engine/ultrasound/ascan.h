#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "engine/ultrasound/pulse.h"
#include "engine/ultrasound/through_transmission.h"

namespace utcell::ultrasound {

/// Pulser-receiver and digitizer settings (fixed per job).
struct AscanSettings {
  double gain_db = 0.0;            // receiver gain, −20..100 dB
  double sample_rate_mhz = 100.0;  // 1..1000 MS/s
  double record_length_us = 10.0;
  double start_delay_us = 0.0;  // time of sample 0 after the pulser fires
  /// Fraction of full scale a received amplitude of 1 (a unit plane wave
  /// through a lossless cell) reaches at 0 dB gain: the pulser/probe
  /// sensitivity.
  double reference_fraction = 0.1;
  double noise_rms_counts = 1.0;  // electronic noise, before quantisation
  int bits = 12;                  // digitizer resolution, 8..16
  std::uint64_t seed = 0;         // noise seed (per job)
};

/// Start delay that puts the expected time of flight `pre_trigger_us` after
/// sample 0 (never before the pulser fires). Throws
/// InvalidArgument("pre_trigger_us") if < 0.
double StartDelayForTimeOfFlightUs(double expected_tof_us,
                                   double pre_trigger_us);

/// The electronic-noise deviate of 32 random bits: the standard normal
/// quantile of the bits read as a probability, p = (bits + 1/2) / 2^32, from
/// a 4096-cell table of the quantile function with linear interpolation in
/// each cell (cells finer by 64 for p < 1/256 and p > 255/256, the outermost
/// 2^-16 solved exactly). Φ(x) is within 2e-6 of p everywhere (exactly p at
/// the cell boundaries), so the deviates are normal far beyond what a record
/// can show; |x| <= 6.34 (p >= 2^-33). Never throws.
double StandardNormalFromBits(std::uint32_t bits);

/// The 32 random bits behind sample j's noise in A-scan `ascan_index` of a job
/// seeded `seed`: 64-bit words of SplitMix64's finaliser, keyed by (seed,
/// ascan_index) and counted by j / 2, give samples 2m and 2m + 1 their low and
/// high halves. AscanSynthesizer::Synthesize adds noise_rms_counts ·
/// StandardNormalFromBits of these bits to sample j. Never throws.
std::uint32_t AscanNoiseBits(std::uint64_t seed, std::uint64_t ascan_index,
                             std::uint64_t j);

/// What a synthesis reports besides the samples.
struct AscanInfo {
  int samples = 0;
  int saturated_samples = 0;  // samples that hit a rail (stored at the rail)
  bool saturated = false;
  std::int16_t min_count = 0;
  std::int16_t max_count = 0;
};

/// Digitised A-scan synthesis. Constructed once per job (pulse template,
/// scaling); Synthesize writes into the caller's buffer and allocates nothing,
/// is const and therefore safe to call from several threads.
class AscanSynthesizer {
 public:
  /// Throws InvalidArgument("gain_db" / "sample_rate_mhz" / "record_length_us"
  /// / "start_delay_us" / "noise_rms_counts" / "bits" / "reference_fraction")
  /// for values outside their ranges (record of 1..1,000,000 samples) and from
  /// ValidatePulse.
  AscanSynthesizer(const AscanSettings& settings, const PulseSpec& pulse);

  const AscanSettings& settings() const { return settings_; }
  /// Samples per record: round(record_length_us · sample_rate_mhz).
  int samples() const { return samples_; }
  /// Largest positive count, 2^(bits−1) − 1; the negative rail is −2^(bits−1).
  int full_scale_counts() const { return full_scale_; }

  /// Sample j is taken at start_delay_us + j / sample_rate_mhz. Each arrival
  /// adds |A| · s(t − t_k) with its carrier phase arg(A), scaled by
  /// reference_fraction · 10^(gain/20) · full scale (the pulse from a table
  /// 1/K sample apart, K >= 16, linearly interpolated; an arrival is added
  /// only where its scaled envelope exceeds kNegligibleCounts and the pulse
  /// envelope 1e-5 of its peak); then Gaussian noise of noise_rms_counts
  /// (StandardNormalFromBits of a counter-based generator keyed by (seed,
  /// ascan_index, j): the same index gives the same samples in any order),
  /// then rounding to the nearest count (halves up). Values beyond the rails
  /// are stored at the rail and counted in the returned info (saturated =
  /// true): saturation is reported, never hidden. Allocates nothing. Throws
  /// InvalidArgument("out") unless out.size() == samples().
  AscanInfo Synthesize(std::span<const Arrival> arrivals,
                       std::uint64_t ascan_index,
                       std::span<std::int16_t> out) const;

  /// An arrival's contribution is dropped where its scaled envelope is below
  /// this (counts): each sample then differs from the full sum by less than
  /// (number of arrivals) · kNegligibleCounts before rounding.
  static constexpr double kNegligibleCounts = 1e-3;
  /// Pulse table points per sample period (K above).
  int table_phases() const { return phases_; }

 private:
  struct Prepared;
  bool Prepare(const Arrival& arrival, Prepared* p) const;
  void AddPulse(const Prepared& p, int j_begin, int j_end, double* acc) const;

  AscanSettings settings_;
  int samples_ = 0;
  int full_scale_ = 0;
  double scale_ = 0.0;  // counts per unit received amplitude
  // Pulse table: node i at time (i − half_nodes_) · step_us_, step_us_ =
  // dt / phases_, stored by phase: row p holds nodes p, p + K, p + 2K, ...
  // (row_length_ each, zero past the last node), so that an arrival's
  // samples read contiguous rows.
  double envelope_a_ = 0.0;  // 1/µs²
  double step_us_ = 0.0;
  int phases_ = 0;
  int half_nodes_ = 0;
  int nodes_ = 0;
  int row_length_ = 0;
  std::vector<double> in_phase_;    // env · cos(ω t), by phase
  std::vector<double> quadrature_;  // env · sin(ω t), by phase
};

}  // namespace utcell::ultrasound
