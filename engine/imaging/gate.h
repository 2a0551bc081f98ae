#pragma once

#include <cstddef>
#include <cstdint>
#include <span>

namespace utcell::imaging {

/// An amplitude gate on an A-scan: the time window [start_us, start_us +
/// length_us] (µs after the pulser fires, the digitizer's time base) and a
/// threshold in % of full-screen height (100 % FSH = the digitizer's full
/// scale).
struct Gate {
  double start_us = 0.0;
  double length_us = 1.0;
  double threshold_percent_fsh = 10.0;
};

/// Throws InvalidArgument("start_us" / "length_us" / "threshold_percent_fsh")
/// unless start_us is finite and >= 0, length_us finite and > 0 and the
/// threshold finite and in [0, 100].
void ValidateGate(const Gate& gate);

/// The default through-transmission gate: centred on the expected arrival of
/// the direct pulse, `pulse_length_us` + `arrival_tolerance_us` on either side
/// (so a pulse whose centre arrives up to the tolerance early or late lies
/// wholly inside), never starting before t = 0. The expected arrival is the
/// caller's (e.g. ThroughTransmissionModel::NominalTimeOfFlightUs); the pulse
/// length e.g. twice ultrasound::EnvelopeDuration6dbUs, which covers the
/// envelope down to −24 dB. Choose the tolerance below the wall's round trip
/// 2d/c so the first reverberation stays outside. Throws
/// InvalidArgument("expected_arrival_us" / "pulse_length_us" /
/// "arrival_tolerance_us") for non-finite or negative values (pulse length >
/// 0), and as ValidateGate for the threshold.
Gate CenteredGate(double expected_arrival_us, double pulse_length_us,
                  double arrival_tolerance_us = 1.0,
                  double threshold_percent_fsh = 10.0);

/// One digitised A-scan: sample j is taken at start_us + j / sample_rate_mhz;
/// full_scale_counts is the largest positive count (2^(bits−1) − 1), i.e.
/// 100 % FSH.
struct AscanView {
  std::span<const std::int16_t> samples;
  double start_us = 0.0;
  double sample_rate_mhz = 100.0;
  int full_scale_counts = 2047;
};

/// What a gate measures on one A-scan. Amplitudes are of the rectified signal
/// |s|.
struct GateResult {
  /// False when the gate and the record do not overlap by at least one sample
  /// (then every number below is 0 / NaN and crossed is false).
  bool in_record = false;
  int peak_index = -1;       ///< sample index of the largest |s| in the gate
  double peak_counts = 0.0;  ///< |s| at the peak, sub-sample refined
  double amplitude_percent_fsh = 0.0;  ///< peak_counts / full scale · 100
  /// 20 log10(peak_counts / reference_counts); the peak is floored at half a
  /// count (the quantisation step), so an empty gate gives a finite value.
  double amplitude_db = 0.0;
  double tof_us = 0.0;     ///< time of the peak, sub-sample refined (µs)
  bool crossed = false;    ///< amplitude_percent_fsh >= threshold
  bool saturated = false;  ///< a gated sample sits on a rail of the digitizer
};

/// Gates one A-scan: the largest |s| among the samples whose times lie in the
/// gate, refined by the parabola through it and its two neighbours (vertex
/// within ± half a sample; kept at the sample when the peak is on the gate's
/// edge or saturated, where a parabola means nothing). `reference_counts` is
/// the 0 dB amplitude in counts (e.g. the sound-area level, or full scale).
/// Throws InvalidArgument("reference_counts") unless > 0 and finite,
/// ("sample_rate_mhz") unless > 0 and finite, ("full_scale_counts") unless
/// 1..32767, plus ValidateGate's. Allocates nothing.
GateResult ApplyGate(const Gate& gate, const AscanView& ascan,
                     double reference_counts);

/// The samples ApplyGate reads of a record of `samples` samples starting at
/// `start_us` at `sample_rate_mhz`: [first, first + count), count 0 when the
/// gate misses the record. Never throws.
struct GateSamples {
  std::size_t first = 0;
  std::size_t count = 0;
};
GateSamples GateSamplesOf(const Gate& gate, double start_us,
                          double sample_rate_mhz, std::size_t samples);

}  // namespace utcell::imaging
