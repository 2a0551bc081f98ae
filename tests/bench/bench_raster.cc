// Raster planning speed: seed 000 §5.3's 3D scan, all round a 250 mm section of
// the OD 250 mm tube at 0.75 mm (349,698 points), and its O(lines) estimate.
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <numbers>

#include "engine/parts/shapes.h"
#include "engine/planning/estimate.h"
#include "engine/planning/raster.h"

namespace {

using namespace utcell;

planning::RasterSpec TubeScan() {
  planning::RasterSpec spec;
  spec.region_mm = planning::UvRegion{600, 850, 0, std::numbers::pi * 250};
  spec.step_pitch_mm = 0.75;
  spec.sampling_pitch_mm = 0.75;
  return spec;
}

double PeakRssMiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // Linux: kB
}

void BM_PlanTubeScan(benchmark::State& state) {
  const auto surface = parts::MakeSurfaces(parts::PaperTube())[0];
  const planning::RasterSpec spec = TubeScan();
  std::size_t points = 0;
  for (auto _ : state) {
    const planning::RasterPath path = planning::PlanRaster(*surface, spec);
    points = path.points.size();
    benchmark::DoNotOptimize(path.points.data());
  }
  state.counters["points"] = static_cast<double>(points);
  state.counters["peak_rss_mib"] = PeakRssMiB();
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(points));
}
BENCHMARK(BM_PlanTubeScan)->Unit(benchmark::kMillisecond);

void BM_EstimateTubeScan(benchmark::State& state) {
  const auto surface = parts::MakeSurfaces(parts::PaperTube())[0];
  const planning::RasterSpec spec = TubeScan();
  for (auto _ : state) {
    benchmark::DoNotOptimize(
        planning::EstimateRaster(*surface, spec, 50.0, {50.0, 20.0}));
  }
}
BENCHMARK(BM_EstimateTubeScan)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
