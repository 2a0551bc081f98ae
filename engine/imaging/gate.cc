#include "engine/imaging/gate.h"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::imaging {
void ValidateGate(const Gate& gate) {
  RequireNonNegative(gate.start_us, "start_us",
                     " must be a finite time >= 0 us");
  RequirePositive(gate.length_us, "length_us",
                  " must be a finite length > 0 us");
  if (!std::isfinite(gate.threshold_percent_fsh) ||
      gate.threshold_percent_fsh < 0.0 || gate.threshold_percent_fsh > 100.0) {
    std::ostringstream msg;
    msg << "threshold_percent_fsh = " << gate.threshold_percent_fsh
        << " must lie in [0, 100] % FSH";
    throw InvalidArgument("threshold_percent_fsh", msg.str());
  }
}

Gate CenteredGate(double expected_arrival_us, double pulse_length_us,
                  double arrival_tolerance_us, double threshold_percent_fsh) {
  RequireNonNegative(
      expected_arrival_us, "expected_arrival_us",
      " must be a finite time >= 0 us (the nominal time of flight)");
  RequirePositive(pulse_length_us, "pulse_length_us",
                  " must be a finite duration > 0 us");
  RequireNonNegative(arrival_tolerance_us, "arrival_tolerance_us",
                     " must be a finite duration >= 0 us");
  const double half = pulse_length_us + arrival_tolerance_us;
  Gate gate;
  gate.start_us = std::max(0.0, expected_arrival_us - half);
  gate.length_us = expected_arrival_us + half - gate.start_us;
  gate.threshold_percent_fsh = threshold_percent_fsh;
  ValidateGate(gate);
  return gate;
}

namespace {

// Samples whose times lie in [start, start + length]: [*first, *last], false
// when there are none.
bool GateRange(const Gate& gate, double start_us, double fs,
               std::size_t samples, long long* first, long long* last) {
  const long long n = static_cast<long long>(samples);
  *first = std::max<long long>(0, static_cast<long long>(std::ceil(
                                      (gate.start_us - start_us) * fs - 1e-9)));
  *last = std::min<long long>(
      n - 1, static_cast<long long>(std::floor(
                 (gate.start_us + gate.length_us - start_us) * fs + 1e-9)));
  return *first <= *last;
}

}  // namespace

GateSamples GateSamplesOf(const Gate& gate, double start_us,
                          double sample_rate_mhz, std::size_t samples) {
  long long first = 0, last = 0;
  if (!GateRange(gate, start_us, sample_rate_mhz, samples, &first, &last))
    return {};
  return {static_cast<std::size_t>(first),
          static_cast<std::size_t>(last - first + 1)};
}

GateResult ApplyGate(const Gate& gate, const AscanView& ascan,
                     double reference_counts) {
  ValidateGate(gate);
  RequirePositive(reference_counts, "reference_counts",
                  " must be a finite amplitude > 0 counts");
  RequirePositive(ascan.sample_rate_mhz, "sample_rate_mhz",
                  " must be a finite rate > 0 MHz");
  if (ascan.full_scale_counts < 1 || ascan.full_scale_counts > 32767) {
    throw InvalidArgument(
        "full_scale_counts",
        "full_scale_counts = " + std::to_string(ascan.full_scale_counts) +
            " must lie in 1..32767");
  }
  GateResult out;
  out.amplitude_db = std::nan("");
  out.tof_us = std::nan("");
  const double fs = ascan.sample_rate_mhz;
  long long first = 0, last = 0;
  if (!GateRange(gate, ascan.start_us, fs, ascan.samples.size(), &first, &last))
    return out;
  out.in_record = true;

  const int fsc = ascan.full_scale_counts;
  // The first sample of the largest magnitude, in two passes without
  // branches on the data (they vectorise): the extremes, then where the
  // magnitude is first reached. The same sample as a scan keeping the first
  // strictly larger one.
  const std::int16_t* window = ascan.samples.data() + first;
  const std::size_t count = static_cast<std::size_t>(last - first + 1);
  int lowest = window[0], highest = window[0], peak_abs = 0;
  for (std::size_t j = 0; j < count; ++j) {
    const int v = window[j];
    lowest = std::min(lowest, v);
    highest = std::max(highest, v);
    peak_abs = std::max(peak_abs, std::abs(v));
  }
  out.saturated = highest >= fsc || lowest <= -fsc - 1;
  std::size_t at = 0;
  while (std::abs(static_cast<int>(window[at])) != peak_abs) ++at;
  const long long peak = first + static_cast<long long>(at);
  double offset = 0.0;  // of the vertex from the peak sample, in samples
  double value = peak_abs;
  const bool saturated_peak = peak_abs >= fsc;
  if (!saturated_peak && peak > first && peak < last) {
    const double ym = std::abs(static_cast<int>(ascan.samples[peak - 1]));
    const double y0 = peak_abs;
    const double yp = std::abs(static_cast<int>(ascan.samples[peak + 1]));
    const double curvature = ym - 2.0 * y0 + yp;
    if (curvature < 0.0) {
      offset = std::clamp(0.5 * (ym - yp) / curvature, -0.5, 0.5);
      value = y0 - 0.25 * (ym - yp) * offset;
    }
  }
  out.peak_index = static_cast<int>(peak);
  out.peak_counts = value;
  out.amplitude_percent_fsh = 100.0 * value / fsc;
  out.amplitude_db = 20.0 * std::log10(std::max(value, 0.5) / reference_counts);
  out.tof_us = ascan.start_us + (static_cast<double>(peak) + offset) / fs;
  out.crossed = out.amplitude_percent_fsh >= gate.threshold_percent_fsh;
  return out;
}

}  // namespace utcell::imaging
