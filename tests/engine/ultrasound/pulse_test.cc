#include "engine/ultrasound/pulse.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

TEST(PulseTest, PaperProbeEnvelopeDuration) {
  // Reference §5: 2.25 MHz, B = 0.6 → −6 dB envelope duration ≈ 0.65 µs.
  const PulseSpec spec{2.25, 0.6};
  EXPECT_NEAR(EnvelopeDuration6dbUs(spec), 0.65, 0.01);
  EXPECT_NEAR(EnvelopeDuration6dbUs(spec) * 2.25, 1.5, 0.05);  // ≈ 1.5 cycles
  EXPECT_NEAR(PulseValue(spec, 0.0), 1.0, 1e-15);
  const double half = 0.5 * EnvelopeDuration6dbUs(spec);
  EXPECT_NEAR(std::exp(-EnvelopeCoefficient(spec) * half * half), 0.5, 1e-12);
}

TEST(PulseTest, SpectrumIsHalfAtBandEdges) {
  // The Fourier transform of the pulse is a Gaussian around f_c; at f_c (1 ±
  // B/2) it is half its peak. Check by direct numerical transform.
  const PulseSpec spec{2.25, 0.6};
  auto spectrum = [&](double f) {
    double re = 0.0, im = 0.0;
    for (double t = -5.0; t <= 5.0; t += 0.001) {
      const double s = PulseValue(spec, t);
      re += s * std::cos(2 * M_PI * f * t);
      im += s * std::sin(2 * M_PI * f * t);
    }
    return std::hypot(re, im);
  };
  const double peak = spectrum(2.25);
  EXPECT_NEAR(spectrum(2.25 * 0.7) / peak, 0.5, 0.01);
  EXPECT_NEAR(spectrum(2.25 * 1.3) / peak, 0.5, 0.01);
}

TEST(PulseTest, TemplateMatchesAnalyticPulse) {
  const PulseSpec spec{2.25, 0.6};
  const PulseTemplate tpl(spec, 0.01 / 16.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ut(-2.0, 2.0), up(-M_PI, M_PI);
  for (int i = 0; i < 1000; ++i) {
    const double t = ut(rng), phase = up(rng);
    EXPECT_NEAR(tpl.Evaluate(t, std::cos(phase), std::sin(phase)),
                PulseValue(spec, t, phase), 1e-5);
  }
  EXPECT_EQ(tpl.Evaluate(tpl.half_width_us() + 0.1, 1.0, 0.0), 0.0);
  EXPECT_EQ(tpl.Evaluate(-tpl.half_width_us() - 0.1, 1.0, 0.0), 0.0);
  EXPECT_LT(std::abs(PulseValue(spec, tpl.half_width_us())), 1e-5);
}

TEST(PulseTest, Validation) {
  EXPECT_THROW(EnvelopeCoefficient({0.0, 0.6}), InvalidArgument);
  EXPECT_THROW(EnvelopeCoefficient({2.25, 0.0}), InvalidArgument);
  EXPECT_THROW(PulseTemplate({2.25, 0.6}, 0.0), InvalidArgument);
  EXPECT_THROW(PulseTemplate({2.25, 0.6}, 0.1), InvalidArgument);
}

}  // namespace
}  // namespace utcell::ultrasound
