#pragma once

#include <vector>

namespace utcell::ultrasound {

/// A broadband probe's pulse: a Gaussian-modulated cosine
/// s(t) = exp(−a t²) cos(2π f_c t), a = (π f_c B)² / (4 ln 2), B the −6 dB
/// fractional bandwidth (the form of scipy.signal.gausspulse with bwr = −6 dB).
/// Time in µs.
struct PulseSpec {
  double center_frequency_mhz = 2.25;
  double fractional_bandwidth = 0.6;  // −6 dB, of the amplitude spectrum
};

/// Throws InvalidArgument("center_frequency_mhz") unless 0.1–100 MHz and
/// ("fractional_bandwidth") unless 0.05–2.
void ValidatePulse(const PulseSpec& spec);

/// The envelope coefficient a in 1/µs².
double EnvelopeCoefficient(const PulseSpec& spec);

/// Full duration (µs) of the envelope above half its peak (−6 dB): 2 sqrt(ln 2
/// / a).
double EnvelopeDuration6dbUs(const PulseSpec& spec);

/// s(t) with a phase: exp(−a t²) cos(2π f_c t − phase_rad).
double PulseValue(const PulseSpec& spec, double t_us, double phase_rad = 0.0);

/// The pulse sampled once per job on a fine grid (in-phase env·cos and
/// quadrature env·sin), so that a shifted and phase-rotated copy can be added
/// to an A-scan by table look-up and linear interpolation, with no
/// transcendental per sample.
class PulseTemplate {
 public:
  /// `step_us`: template spacing; the support is where the envelope exceeds
  /// `floor` (default 1e-5, i.e. −100 dB). Throws InvalidArgument from
  /// ValidatePulse and
  /// ("step_us") unless 0 < step_us <= a tenth of a period.
  PulseTemplate(const PulseSpec& spec, double step_us, double floor = 1e-5);

  const PulseSpec& spec() const { return spec_; }
  /// The pulse is zero outside [−half_width_us, +half_width_us].
  double half_width_us() const { return half_width_us_; }
  double step_us() const { return step_us_; }

  /// exp(−a t²) cos(2π f_c t − phase) ≈ in(t) cos(phase) + quad(t) sin(phase),
  /// by linear interpolation; 0 outside the support.
  double Evaluate(double t_us, double cos_phase, double sin_phase) const {
    const double u = (t_us + half_width_us_) * inv_step_;
    if (!(u >= 0.0) || u >= last_) return 0.0;
    const int i = static_cast<int>(u);
    const double f = u - i;
    const double in = in_phase_[i] + f * (in_phase_[i + 1] - in_phase_[i]);
    const double qu =
        quadrature_[i] + f * (quadrature_[i + 1] - quadrature_[i]);
    return in * cos_phase + qu * sin_phase;
  }

 private:
  PulseSpec spec_;
  double step_us_ = 0.0;
  double inv_step_ = 0.0;
  double half_width_us_ = 0.0;
  double last_ = 0.0;
  std::vector<double> in_phase_;
  std::vector<double> quadrature_;
};

}  // namespace utcell::ultrasound
