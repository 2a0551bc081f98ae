// Throughput of the trajectory post-processing (seed 000 Eq. 10–21) on one
// core, against its floor: the cost of just reading the points, and of parsing
// them from CSV. Items are trajectory points.

#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "engine/geometry/euler.h"
#include "engine/planning/cam_import.h"
#include "engine/planning/postprocess.h"

namespace {

using utcell::planning::CamPoint;

constexpr std::size_t kPoints = 1'000'000;

// A zig-zag over a 250 mm cylinder (seed 000 §4.2), lines along the axis,
// 0.5 mm sampling, 1000 points per line, 15 mm step.
const std::vector<CamPoint>& Trajectory() {
  static const std::vector<CamPoint> points = [] {
    std::vector<CamPoint> p;
    p.reserve(kPoints);
    constexpr std::size_t kPerLine = 1000;
    for (std::size_t i = 0; i < kPoints; ++i) {
      const std::size_t line = i / kPerLine, s = i % kPerLine;
      const double u =
          0.5 * static_cast<double>(line % 2 == 0 ? s : kPerLine - 1 - s);
      const double phi = 15.0 * static_cast<double>(line) / 125.0;
      const Eigen::Vector3d n(0.0, std::cos(phi), std::sin(phi));
      p.push_back({Eigen::Vector3d(u, 0, 0) + 125.0 * n, n});
    }
    return p;
  }();
  return points;
}

const std::string& TrajectoryCsv() {
  static const std::string text = [] {
    std::string t = "x,y,z,tx,ty,tz\n";
    t.reserve(kPoints * 80);
    char line[256];
    for (const CamPoint& p : Trajectory()) {
      const int n = std::snprintf(
          line, sizeof line, "%.4f,%.4f,%.4f,%.9f,%.9f,%.9f\n", p.p_W.x(),
          p.p_W.y(), p.p_W.z(), p.n_W.x(), p.n_W.y(), p.n_W.z());
      t.append(line, static_cast<std::size_t>(n));
    }
    return t;
  }();
  return text;
}

void BM_Postprocess(benchmark::State& state) {
  const std::vector<CamPoint>& points = Trajectory();
  std::vector<utcell::planning::PointFrame> out(points.size());
  const utcell::planning::PostprocessOptions options{.x_axis_constraint =
                                                         state.range(0) != 0};
  for (auto _ : state) {
    const auto summary =
        utcell::planning::PostprocessTrajectory(points, options, out);
    benchmark::DoNotOptimize(summary);
    benchmark::DoNotOptimize(out.data());
    benchmark::ClobberMemory();
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(points.size()));
  state.SetLabel(options.x_axis_constraint ? "x_axis_constraint"
                                           : "local motion");
}
BENCHMARK(BM_Postprocess)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

// Floor: read every input value once.
void BM_ReadPointsFloor(benchmark::State& state) {
  const std::vector<CamPoint>& points = Trajectory();
  for (auto _ : state) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const CamPoint& p : points) sum += p.p_W + p.n_W;
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(points.size()));
}
BENCHMARK(BM_ReadPointsFloor)->Unit(benchmark::kMillisecond);

// The Euler step alone (Eq. 17–21), on the frames of the trajectory.
void BM_EulerFromRotation(benchmark::State& state) {
  const std::vector<CamPoint>& points = Trajectory();
  std::vector<utcell::planning::PointFrame> frames =
      utcell::planning::PostprocessTrajectory(points);
  for (auto _ : state) {
    double sum = 0.0;
    for (const auto& f : frames) {
      const auto e = utcell::geometry::EulerXyzFromRotation(f.R_WP);
      sum += e.alpha_rad + e.beta_rad + e.gamma_rad;
    }
    benchmark::DoNotOptimize(sum);
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(frames.size()));
}
BENCHMARK(BM_EulerFromRotation)->Unit(benchmark::kMillisecond);

// Parsing the same trajectory from CSV text (about 75 bytes a line).
void BM_ParseCamCsv(benchmark::State& state) {
  const std::string& text = TrajectoryCsv();
  for (auto _ : state) {
    std::vector<CamPoint> points = utcell::planning::ParseCamCsv(text);
    benchmark::DoNotOptimize(points.data());
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(kPoints));
  state.SetBytesProcessed(state.iterations() *
                          static_cast<std::int64_t>(text.size()));
}
BENCHMARK(BM_ParseCamCsv)->Unit(benchmark::kMillisecond);

}  // namespace

BENCHMARK_MAIN();
