// Angle-beam pulse-echo A-scans synthesised per second on one core: a 60°
// shear probe (5 MHz, 6.35 mm, Rexolite wedge) on a circumferential weld in
// a 12 mm steel wall, poses rastered over the weld's three defects (Arg 1) or
// clear of them (Arg 0); each A-scan is the beam trace, the arrivals of the
// defects' elements and the grain, and the 12-bit synthesis at 50 MS/s.
#include <benchmark/benchmark.h>

#include <cmath>
#include <vector>

#include "engine/ultrasound/ascan.h"
#include "engine/welds/weld_echoes.h"

namespace {

using namespace utcell;
using namespace utcell::welds;

struct Setup {
  WeldPart part;
  ultrasound::AngleBeamProbe probe;
  ultrasound::Solid solid;
  ultrasound::AscanSettings settings;
  Setup() {
    part.shape = CircumferentialWeld{.radius_mm = 150.0, .z_mm = 0.0};
    part.wall_mm = 12.0;
    part.material = *FindWallMaterial("steel");
    part.defects = {
        {"sdh", 60.0, -3.0, 8.0, SideDrilledHole{.diameter_mm = 1.0}},
        {"lof", 70.0, 0.0, 9.0, LackOfFusion{.side = -1}},
        {"root", 80.0, -1.0, 0.0, Notch{}}};
    settings.sample_rate_mhz = 50.0;
    settings.start_delay_us = 5.0;
    settings.record_length_us = 40.0;
    settings.gain_db = 50.0;
  }
};

void BM_AngleBeamAscan(benchmark::State& state) {
  const Setup s;
  const WeldGeometry g(s.part);
  const ultrasound::AngleBeam beam(s.probe, s.solid);
  EchoOptions options;
  options.grain_db = state.range(1) ? -40.0 : -INFINITY;
  const EchoModel model(WallOf(g), beam,
                        DiscretizeDefects(g, beam.wavelength_mm() / 4, 200000),
                        options);
  const ultrasound::AscanSynthesizer synth(s.settings, {5.0, 0.6});
  std::vector<std::int16_t> samples(synth.samples());
  std::vector<ultrasound::Arrival> arrivals;
  const double s0 = state.range(0) ? 55.0 : 300.0;
  std::uint64_t index = 0;
  for (auto _ : state) {
    const ProbePose pose{s0 + 0.5 * static_cast<double>(index % 60),
                         12.0 + static_cast<double>(index / 60 % 20), 1};
    const PoseFrame pf = PoseOnWeld(g, pose);
    model.Arrivals(pf.exit_point, pf.normal, pf.across, &arrivals);
    synth.Synthesize(arrivals, index++, samples);
    benchmark::DoNotOptimize(samples.data());
  }
  state.counters["ascans_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  state.counters["elements"] = static_cast<double>(
      DiscretizeDefects(g, beam.wavelength_mm() / 4, 200000).size());
}
// Args: poses over the defects?, grain?
BENCHMARK(BM_AngleBeamAscan)->Args({0, 0})->Args({0, 1})->Args({1, 1});

// The beam's two legs (to the full skip) traced per second: on the
// circumferential weld's cylinder (Arg 0, closed form) and on an elbow weld's
// torus (Arg 1: r 100, R_b 300, 12 mm, the probe 11 to 40 mm onto the elbow
// round the whole weld; ElbowRayToSurface's sampling and Newton).
void BM_TraceBeam(benchmark::State& state) {
  Setup s;
  if (state.range(0)) {
    s.part.shape = ElbowWeld{.radius_mm = 100.0,
                             .bend_radius_mm = 300.0,
                             .z_mm = 0.0,
                             .bend_azimuth_rad = 0.0};
  }
  const WeldGeometry g(s.part);
  const ultrasound::AngleBeam beam(s.probe, s.solid);
  EchoOptions options;
  const EchoModel model(WallOf(g), beam, {}, options);
  std::vector<PoseFrame> poses;
  for (int i = 0; i < 64; ++i) {
    for (int j = 0; j < 30; ++j) {
      poses.push_back(
          PoseOnWeld(g, {g.weld_length_mm() * i / 64.0, 11.0 + j, 1}));
    }
  }
  std::size_t k = 0;
  for (auto _ : state) {
    const PoseFrame& pf = poses[k++ % poses.size()];
    const BeamPath path =
        TraceBeam(model.wall(), beam, pf.exit_point,
                  model.RefractedDirection(pf.normal, pf.across), 2);
    benchmark::DoNotOptimize(path.leg[1].length_mm);
  }
  state.counters["traces_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
// Args: elbow?
BENCHMARK(BM_TraceBeam)->Arg(0)->Arg(1);

void BM_DacCalibration(benchmark::State& state) {
  const ultrasound::AngleBeam beam(ultrasound::AngleBeamProbe{},
                                   ultrasound::Solid{});
  ultrasound::AscanSettings s;
  s.sample_rate_mhz = 100.0;
  s.start_delay_us = 5.0;
  s.record_length_us = 75.0;
  for (auto _ : state) {
    const DacCurve dac = CalibrateDac(beam, CalibrationBlock{}, s);
    benchmark::DoNotOptimize(dac.points.data());
  }
}
BENCHMARK(BM_DacCalibration)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
