#pragma once

#include <cstdint>
#include <span>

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
  /// reference_fraction · 10^(gain/20) · full scale; then noise (a
  /// counter-based generator keyed by (seed, ascan_index, j): the same index
  /// gives the same samples in any order), then rounding to counts. Values
  /// beyond the rails are stored at the rail and counted in the returned info
  /// (saturated = true): saturation is reported, never hidden. Throws
  /// InvalidArgument("out") unless out.size() == samples().
  AscanInfo Synthesize(std::span<const Arrival> arrivals,
                       std::uint64_t ascan_index,
                       std::span<std::int16_t> out) const;

 private:
  AscanSettings settings_;
  PulseTemplate pulse_;
  int samples_ = 0;
  int full_scale_ = 0;
  double scale_ = 0.0;  // counts per unit received amplitude
};

}  // namespace utcell::ultrasound
