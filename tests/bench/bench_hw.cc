// Records per second of the whole emulated cell (two controllers on their
// 4 ms cycle, the 10 kHz position board, pulser, digitizer and the
// through-transmission model with A-scan synthesis) on the paper's box scan:
// a flat 200 × 100 mm patch of the 12 mm PMMA wall at 0.5 mm pitch, water
// paths 61 mm, 2.25 MHz probes, 50 MHz × 20 µs records, 50 mm/s. The
// counters compare the rate with the board's 10 kHz ceiling and with real
// time. BM_TubeLine runs a tube line with the positioner turning the part.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>

#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

class CountingSink : public RecordSink {
 public:
  void Consume(std::span<const Record> records,
               std::span<const std::int16_t> samples) override {
    records_ += records.size();
    if (!samples.empty()) checksum_ += samples[samples.size() / 2];
  }
  std::uint64_t records_ = 0;
  std::int64_t checksum_ = 0;
};

const EmulatedCellConfig& BoxConfig() {
  static const EmulatedCellConfig config = [] {
    testing::ScanSpec spec;
    spec.length_u_mm = 200.0;
    spec.length_v_mm = 100.0;
    spec.pitch_mm = 0.5;
    spec.speed_mm_per_s = 50.0;
    return testing::MakeConfig(spec);
  }();
  return config;
}

// A 40 × 20 mm patch, for the slower variants.
const EmulatedCellConfig& SmallConfig() {
  static const EmulatedCellConfig config = [] {
    testing::ScanSpec spec;
    spec.length_u_mm = 40.0;
    spec.length_v_mm = 20.0;
    return testing::MakeConfig(spec);
  }();
  return config;
}

void RunCell(benchmark::State& state, EmulatedCellConfig config,
             std::size_t workers = 0) {
  std::uint64_t records = 0;
  double cell_time = 0.0, wall = 0.0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    EmulatedCell cell(config);
    FastClock clock;
    CountingSink sink;
    AcquisitionOptions options;
    options.workers = workers;
    const AcquisitionResult r = cell.Run(clock, sink, options);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
                .count();
    if (!r.completed) state.SkipWithError(r.error.c_str());
    records += sink.records_;
    cell_time += r.cell_time_s;
    benchmark::DoNotOptimize(sink.checksum_);
  }
  const double rate = static_cast<double>(records) / wall;
  state.SetItemsProcessed(static_cast<std::int64_t>(records));
  state.counters["records"] =
      static_cast<double>(records) / static_cast<double>(state.iterations());
  state.counters["records_per_s"] = rate;
  state.counters["x_board_10kHz"] = rate / kBoardMaxSampleRateHz;
  state.counters["x_realtime"] = cell_time / wall;
}

void BM_BoxScan(benchmark::State& state) { RunCell(state, BoxConfig()); }
BENCHMARK(BM_BoxScan)->Unit(benchmark::kMillisecond)->Iterations(2);

// The same scan with a given number of workers (poses and A-scans): the
// ratio of the rates is the acquisition's scaling over cores (records are
// the same for any count).
void BM_BoxScanWorkers(benchmark::State& state) {
  RunCell(state, BoxConfig(), static_cast<std::size_t>(state.range(0)));
}
BENCHMARK(BM_BoxScanWorkers)
    ->ArgName("workers")
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2)
    ->UseRealTime();

// With the slave 4 ms behind and 0.05 mm position noise: misaligned probes,
// more diffraction-table nodes.
void BM_BoxScanSyncFaults(benchmark::State& state) {
  EmulatedCellConfig c = BoxConfig();
  c.emulation.sync_offset_ms = 4.0;
  c.emulation.sync_jitter_ms = 0.5;
  c.emulation.position_noise_mm = 0.05;
  c.emulation.seed = 1;
  RunCell(state, c);
}
BENCHMARK(BM_BoxScanSyncFaults)->Unit(benchmark::kMillisecond)->Iterations(2);

// Fast diffraction table against the full receiver-face quadrature.
void BM_SmallScan(benchmark::State& state) {
  EmulatedCellConfig c = SmallConfig();
  c.scene.fast_diffraction = state.range(0) != 0;
  c.emulation.sync_offset_ms = 4.0;
  RunCell(state, c);
}
BENCHMARK(BM_SmallScan)
    ->ArgName("fast_diffraction")
    ->Arg(1)
    ->Arg(0)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

// Seed 000's tube on the dual_staubli cell: one circumferential line of
// 200 mm on the outer surface (92°, 2 mm sampling), the positioner turning
// the part under the still robots as the master's external axis; the board
// triggers every 0.5 mm of master-probe arc (58 mm on its 36 mm circle).
void BM_TubeLine(benchmark::State& state) {
  static const EmulatedCellConfig config =
      testing::MakeTubeConfig(0.0, 200.0, 2.0, 50.0, 0.5);
  RunCell(state, config);
}
BENCHMARK(BM_TubeLine)->Unit(benchmark::kMillisecond)->Iterations(2);

// Motion and triggering alone (controllers + board, no A-scans).
void BM_BoxScanBoardOnly(benchmark::State& state) {
  std::uint64_t triggers = 0;
  for (auto _ : state) {
    EmulatedCell cell(BoxConfig());
    cell.master().Load(cell.job().window, ProgramArm::kMaster);
    cell.slave().Load(cell.job().window, ProgramArm::kSlave);
    cell.board().Arm(0.0);
    cell.master().Start(0.0);
    cell.slave().Start(0.0);
    std::vector<TriggerEvent> events;
    const double end = cell.master().MotionEndS() + 0.1;
    for (double t = 0.05; t < end; t += 0.05) {
      events.clear();
      cell.board().Poll(t, &events);
      cell.master().ReleaseBefore(t);
      cell.slave().ReleaseBefore(t);
      triggers += events.size();
    }
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(triggers));
}
BENCHMARK(BM_BoxScanBoardOnly)->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace utcell::hw
BENCHMARK_MAIN();
