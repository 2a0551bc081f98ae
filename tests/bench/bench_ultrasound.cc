// Speed of the ultrasound engine: MGB field points per second per core, and
// A-scans synthesised per second (1000-sample records) with and without a
// defect in the beam. The BM_Trigger* and BM_Synthesis* benchmarks break down
// the digitizer's per-trigger cost for the seed-000 scan at 3-D scale
// (50 MHz × 20 µs records, 2.25 MHz probes, 12 mm PMMA, 61 mm water paths):
// the forward model with the diffraction cache, and the synthesis with and
// without noise and arrivals.
#include <benchmark/benchmark.h>

#include <random>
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
  Eigen::Isometry3d X_WTx = Eigen::Isometry3d::Identity();
  X_WTx.translation().z() = -61.0;
  Eigen::Isometry3d X_WRx = Eigen::Isometry3d::Identity();
  X_WRx.linear() = Eigen::AngleAxisd(M_PI + (misaligned ? 0.01 : 0.0),
                                     Eigen::Vector3d::UnitX())
                       .toRotationMatrix();
  X_WRx.translation() = Eigen::Vector3d(misaligned ? 0.5 : 0.0, 0.0, 73.0);
  BeamDefect defect;
  defect.z_mm = 67.0;
  defect.diameter_mm = 6.0;
  std::uint64_t index = 0;
  for (auto _ : state) {
    defect.center_x_mm = 0.001 * static_cast<double>(index % 4000) - 2.0;
    const auto r =
        model.Evaluate(X_WTx, X_WRx,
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

// The digitizer's configuration on the seed-000 scan (hw/ test cell).
AscanSettings TubeSettings(const ThroughTransmissionModel& model) {
  AscanSettings settings;
  settings.gain_db = 10.0;
  settings.sample_rate_mhz = 50.0;
  settings.record_length_us = 20.0;
  settings.start_delay_us =
      StartDelayForTimeOfFlightUs(model.NominalTimeOfFlightUs(), 1.0);
  settings.noise_rms_counts = 1.0;
  settings.seed = 7;
  return settings;
}

// Probe poses along a raster line, with 0.05 mm of position noise on the
// receiver (as the emulated digitizer sees them), precomputed.
struct TubePoses {
  std::vector<Eigen::Isometry3d> tx, rx;
  explicit TubePoses(int n) {
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 0.05);
    for (int i = 0; i < n; ++i) {
      Eigen::Isometry3d X_WTx = Eigen::Isometry3d::Identity();
      X_WTx.translation() = Eigen::Vector3d(0.5 * i, 0.0, -61.0);
      Eigen::Isometry3d X_WRx = Eigen::Isometry3d::Identity();
      X_WRx.linear() =
          Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).toRotationMatrix();
      X_WRx.translation() =
          Eigen::Vector3d(0.5 * i + noise(rng), noise(rng), 73.0 + noise(rng));
      tx.push_back(X_WTx);
      rx.push_back(X_WRx);
    }
  }
};

ThroughTransmissionSetup TubeSetup() {
  ThroughTransmissionSetup s = Setup();
  s.defect_planes_mm = {67.0};
  return s;
}

// Forward model per trigger, fast path (diffraction cache warm).
void BM_TriggerPhysics(benchmark::State& state) {
  const ThroughTransmissionModel model(TubeSetup());
  DiffractionCache cache(model);
  const TubePoses poses(4096);
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        model.Evaluate(poses.tx[i], poses.rx[i], {}, &cache));
    i = (i + 1) % poses.tx.size();
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["nodes"] = static_cast<double>(cache.nodes_computed());
}
BENCHMARK(BM_TriggerPhysics);

// Synthesis of one record: noise on/off, the model's arrivals or none.
void BM_Synthesis(benchmark::State& state) {
  const bool noise = state.range(0) != 0;
  const bool pulses = state.range(1) != 0;
  const ThroughTransmissionModel model(TubeSetup());
  AscanSettings settings = TubeSettings(model);
  if (!noise) settings.noise_rms_counts = 0.0;
  const AscanSynthesizer synth(settings, {2.25, 0.6});
  const TubePoses poses(1);
  const ThroughTransmissionResult r = model.Evaluate(poses.tx[0], poses.rx[0]);
  const std::span<const Arrival> arrivals =
      pulses ? r.arrival_span() : std::span<const Arrival>();
  std::vector<std::int16_t> out(synth.samples());
  std::uint64_t index = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(synth.Synthesize(arrivals, index++, out));
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["samples_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * synth.samples(),
      benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Synthesis)
    ->ArgNames({"noise", "pulses"})
    ->Args({1, 1})
    ->Args({1, 0})
    ->Args({0, 1})
    ->Args({0, 0});

// The digitizer's per-trigger work without the robots' kinematics: the
// forward model (fast path) and the synthesis of its arrivals with noise.
void BM_TriggerRecord(benchmark::State& state) {
  const ThroughTransmissionModel model(TubeSetup());
  DiffractionCache cache(model);
  const AscanSynthesizer synth(TubeSettings(model), {2.25, 0.6});
  const TubePoses poses(4096);
  std::vector<std::int16_t> out(synth.samples());
  std::uint64_t index = 0;
  for (auto _ : state) {
    const std::size_t i = index % poses.tx.size();
    const auto r = model.Evaluate(poses.tx[i], poses.rx[i], {}, &cache);
    benchmark::DoNotOptimize(synth.Synthesize(r.arrival_span(), index++, out));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_TriggerRecord);

}  // namespace
}  // namespace utcell::ultrasound
BENCHMARK_MAIN();
