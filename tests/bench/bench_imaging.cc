// C-scan imaging at the size of seed 000's 3D tube image: 349 k records
// (250 mm along the axis × the whole circumference, 0.75 mm pitch: 333 ×
// 1047 cells), gridded, rendered to PNG, meshed and written as PLY and glTF.

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "engine/imaging/cscan.h"
#include "engine/imaging/gate.h"
#include "engine/imaging/mesh_export.h"
#include "engine/parts/shapes.h"

namespace {

using namespace utcell::imaging;

constexpr double kPeriodMm = std::numbers::pi * 250.0;

const std::vector<CscanSample>& TubeSamples() {
  static const std::vector<CscanSample> s = [] {
    std::vector<CscanSample> out;
    std::mt19937_64 rng(3);
    std::normal_distribution<double> jitter(0.0, 0.05), noise(0.0, 0.2);
    for (int j = 0; j < 1047; ++j) {
      for (int i = 0; i < 333; ++i) {
        const double u = 0.75 * i, v = j * kPeriodMm / 1047;
        const double dip = std::hypot(u - 120.0, v - 400.0) < 2.5 ? -6.0 : 0.0;
        out.push_back(
            {u + jitter(rng), v + jitter(rng), -3.0 + dip + noise(rng)});
      }
    }
    return out;
  }();
  return s;
}

const Cscan& TubeCscan() {
  static const Cscan c = [] {
    const GridSpec g = DeriveGridSpec(TubeSamples(), 0.75, 0.75, kPeriodMm);
    GriddingOptions o;
    o.v_period_mm = kPeriodMm;
    return GridSamples(TubeSamples(), g, Quantity::kAmplitudeDb, o);
  }();
  return c;
}

void BM_GridTube349k(benchmark::State& state) {
  const auto& samples = TubeSamples();
  GriddingOptions o;
  o.v_period_mm = kPeriodMm;
  for (auto _ : state) {
    const GridSpec g = DeriveGridSpec(samples, 0.75, 0.75, kPeriodMm);
    Cscan c = GridSamples(samples, g, Quantity::kAmplitudeDb, o);
    benchmark::DoNotOptimize(c.values.data());
  }
  state.SetItemsProcessed(state.iterations() * samples.size());
}
BENCHMARK(BM_GridTube349k)->Unit(benchmark::kMillisecond);

void BM_PngTube349k(benchmark::State& state) {
  const Cscan& c = TubeCscan();
  CscanRenderOptions o;
  o.job = "bench";
  o.data_width_px = 1000;
  std::size_t bytes = 0;
  for (auto _ : state) {
    const auto png = CscanPng(c, o);
    bytes = png.size();
    benchmark::DoNotOptimize(png.data());
  }
  state.counters["png_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_PngTube349k)->Unit(benchmark::kMillisecond);

void BM_MeshTube349k(benchmark::State& state) {
  const Cscan& c = TubeCscan();
  std::shared_ptr<const utcell::parts::Surface> outer;
  for (const auto& s :
       utcell::parts::MakeSurfaces(utcell::parts::PaperTube())) {
    if (s->name() == "outer") outer = s;
  }
  for (auto _ : state) {
    const ColoredMesh m = BuildCscanMesh(c, *outer);
    benchmark::DoNotOptimize(m.positions_W.data());
  }
  state.SetItemsProcessed(state.iterations() * c.values.size());
}
BENCHMARK(BM_MeshTube349k)->Unit(benchmark::kMillisecond);

void BM_PlyAndGlbTube349k(benchmark::State& state) {
  const Cscan& c = TubeCscan();
  std::shared_ptr<const utcell::parts::Surface> outer;
  for (const auto& s :
       utcell::parts::MakeSurfaces(utcell::parts::PaperTube())) {
    if (s->name() == "outer") outer = s;
  }
  const ColoredMesh m = BuildCscanMesh(c, *outer);
  std::size_t ply = 0, glb = 0;
  for (auto _ : state) {
    const auto a = EncodePly(m);
    const auto b = EncodeGlb(m);
    ply = a.size();
    glb = b.size();
    benchmark::DoNotOptimize(a.data());
    benchmark::DoNotOptimize(b.data());
  }
  state.counters["ply_MB"] = ply / 1e6;
  state.counters["glb_MB"] = glb / 1e6;
}
BENCHMARK(BM_PlyAndGlbTube349k)->Unit(benchmark::kMillisecond);

void BM_Gate1000Samples(benchmark::State& state) {
  std::vector<std::int16_t> s(1000);
  for (int j = 0; j < 1000; ++j) {
    s[j] = static_cast<std::int16_t>(
        1500.0 * std::exp(-std::pow((j - 500) / 30.0, 2)) *
        std::cos(2 * std::numbers::pi * 2.25 * j / 50.0));
  }
  const AscanView view{s, 80.0, 50.0, 2047};
  const Gate gate = CenteredGate(90.0, 1.3, 1.0);
  for (auto _ : state) {
    benchmark::DoNotOptimize(ApplyGate(gate, view, 2047.0));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Gate1000Samples);

}  // namespace

BENCHMARK_MAIN();
