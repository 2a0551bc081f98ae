#include "engine/ultrasound/pulse.h"

#include <cmath>
#include <sstream>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

void ValidatePulse(const PulseSpec& spec) {
  if (!(spec.center_frequency_mhz >= 0.1 &&
        spec.center_frequency_mhz <= 100.0)) {
    std::ostringstream msg;
    msg << "center_frequency_mhz = " << spec.center_frequency_mhz
        << " must lie in [0.1, 100] MHz";
    throw InvalidArgument("center_frequency_mhz", msg.str());
  }
  if (!(spec.fractional_bandwidth >= 0.05 &&
        spec.fractional_bandwidth <= 2.0)) {
    std::ostringstream msg;
    msg << "fractional_bandwidth = " << spec.fractional_bandwidth
        << " must lie in [0.05, 2] (−6 dB bandwidth / centre frequency)";
    throw InvalidArgument("fractional_bandwidth", msg.str());
  }
}

double EnvelopeCoefficient(const PulseSpec& spec) {
  ValidatePulse(spec);
  const double x = kPi * spec.center_frequency_mhz * spec.fractional_bandwidth;
  return x * x / (4.0 * std::log(2.0));
}

double EnvelopeDuration6dbUs(const PulseSpec& spec) {
  return 2.0 * std::sqrt(std::log(2.0) / EnvelopeCoefficient(spec));
}

double PulseValue(const PulseSpec& spec, double t_us, double phase_rad) {
  const double a = EnvelopeCoefficient(spec);
  return std::exp(-a * t_us * t_us) *
         std::cos(2.0 * kPi * spec.center_frequency_mhz * t_us - phase_rad);
}

PulseTemplate::PulseTemplate(const PulseSpec& spec, double step_us,
                             double floor)
    : spec_(spec), step_us_(step_us) {
  const double a = EnvelopeCoefficient(spec);
  const double period = 1.0 / spec.center_frequency_mhz;
  if (!(step_us > 0.0 && step_us <= 0.1 * period)) {
    std::ostringstream msg;
    msg << "step_us = " << step_us << " must lie in (0, " << 0.1 * period
        << "] µs (a tenth of the pulse period)";
    throw InvalidArgument("step_us", msg.str());
  }
  if (!(floor > 0.0 && floor < 1.0)) {
    throw InvalidArgument("floor", "floor must lie in (0, 1)");
  }
  inv_step_ = 1.0 / step_us;
  const int half =
      static_cast<int>(std::ceil(std::sqrt(-std::log(floor) / a) / step_us));
  half_width_us_ = half * step_us;
  const int count = 2 * half + 1;
  in_phase_.resize(count);
  quadrature_.resize(count);
  const double w = 2.0 * kPi * spec.center_frequency_mhz;
  for (int i = 0; i < count; ++i) {
    const double t = (i - half) * step_us;
    const double env = std::exp(-a * t * t);
    in_phase_[i] = env * std::cos(w * t);
    quadrature_[i] = env * std::sin(w * t);
  }
  last_ = count - 1;
}

}  // namespace utcell::ultrasound
