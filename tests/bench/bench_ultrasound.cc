// Speed of the ultrasound engine: MGB field points per second per core, and
// A-scans synthesised per second (1000-sample records) with and without a
// defect in the beam.
#include <benchmark/benchmark.h>

#include <vector>

#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/beam.h"
#include "engine/ultrasound/through_transmission.h"

namespace utcell::ultrasound {
namespace {

const Probe kProbe{2.25, 12.7};

// Pointwise: one plane precomputed, 15 complex exponentials per point.
void BM_MgbPointwise(benchmark::State& state) {
  const MgbBeam beam(kProbe, *FindMaterial("water"));
  const BeamPlane plane = beam.Plane(61.0);
  double x = 0.0;
  for (auto _ : state) {
    for (int i = 0; i < 1000; ++i) {
      benchmark::DoNotOptimize(MgbBeam::Evaluate(plane, x, 0.37 * x));
      x += 1e-3;
      if (x > 8.0) x = 0.0;
    }
  }
  state.SetItemsProcessed(state.iterations() * 1000);
}
BENCHMARK(BM_MgbPointwise);

// Grid per plane: separable exponentials, a few complex multiplies per point.
void BM_MgbGrid(benchmark::State& state) {
  const MgbBeam beam(kProbe, *FindMaterial("water"));
  const int n = static_cast<int>(state.range(0));
  std::vector<double> xs(n);
  for (int i = 0; i < n; ++i) xs[i] = -10.0 + 20.0 * i / (n - 1);
  std::vector<std::complex<double>> scratch(15 * 2 * n), out(n * n);
  double z = 30.0;
  for (auto _ : state) {
    MgbBeam::EvaluateGrid(beam.Plane(z), xs, xs, scratch, out);
    benchmark::DoNotOptimize(out.data());
    z = z > 200.0 ? 30.0 : z + 0.5;
  }
  state.SetItemsProcessed(state.iterations() * n * n);
}
BENCHMARK(BM_MgbGrid)->Arg(64)->Arg(256);

ThroughTransmissionSetup Setup() {
  ThroughTransmissionSetup s;
  s.transmitter = kProbe;
  s.receiver = kProbe;
  s.water = *FindMaterial("water");
  s.wall.material = *FindMaterial("pmma");
  s.wall.thickness_mm = 12.0;
  s.defect_planes_mm = {67.0};
  return s;
}

void BM_Ascan(benchmark::State& state) {
  const bool with_defect = state.range(0) != 0;
  const bool misaligned = state.range(1) != 0;
  const ThroughTransmissionModel model(Setup());
  AscanSettings settings;
  settings.sample_rate_mhz = 100.0;
  settings.record_length_us = 10.0;
  settings.start_delay_us =
      StartDelayForTimeOfFlightUs(model.NominalTimeOfFlightUs(), 2.0);
  settings.noise_rms_counts = 2.0;
  const AscanSynthesizer synth(settings, {2.25, 0.6});
  std::vector<std::int16_t> out(synth.samples());
  Eigen::Isometry3d X_WT = Eigen::Isometry3d::Identity();
  X_WT.translation().z() = -61.0;
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();
  X_WR.linear() = Eigen::AngleAxisd(M_PI + (misaligned ? 0.01 : 0.0),
                                    Eigen::Vector3d::UnitX())
                      .toRotationMatrix();
  X_WR.translation() = Eigen::Vector3d(misaligned ? 0.5 : 0.0, 0.0, 73.0);
  BeamDefect defect;
  defect.z_mm = 67.0;
  defect.diameter_mm = 6.0;
  std::uint64_t index = 0;
  for (auto _ : state) {
    defect.center_x_mm = 0.001 * static_cast<double>(index % 4000) - 2.0;
    const auto r =
        model.Evaluate(X_WT, X_WR,
                       with_defect ? std::span<const BeamDefect>(&defect, 1)
                                   : std::span<const BeamDefect>());
    benchmark::DoNotOptimize(synth.Synthesize(r.arrival_span(), index++, out));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Ascan)
    ->ArgNames({"defect", "misaligned"})
    ->Args({0, 0})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({1, 1});

// Synthesis alone (arrivals given), to separate it from the forward model.
void BM_AscanSynthesisOnly(benchmark::State& state) {
  AscanSettings settings;
  settings.start_delay_us = 80.0;
  settings.noise_rms_counts = 2.0;
  const AscanSynthesizer synth(settings, {2.25, 0.6});
  std::vector<std::int16_t> out(synth.samples());
  const Arrival arrivals[] = {{84.0, 0.5}, {92.0, 0.05}, {100.0, 0.005}};
  std::uint64_t index = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(synth.Synthesize(arrivals, index++, out));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_AscanSynthesisOnly);

}  // namespace
}  // namespace utcell::ultrasound
BENCHMARK_MAIN();
