// Cell benchmarks: IK per pose for each arm (all eight branches plus the
// nearest-branch selection), and a 349 k-point dual-robot tube path (pairing,
// IK with selection for both arms, then every check including collisions).

#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "engine/cell/checks.h"
#include "engine/cell/pairing.h"
#include "engine/kinematics/staubli.h"
#include "server/jobs/parallel.h"
#include "tests/engine/cell/scan_fixtures.h"

namespace {

using namespace utcell;

std::vector<Eigen::Isometry3d> RandomFlangePoses(const kinematics::OpwModel& m,
                                                 int n) {
  std::mt19937 rng(42);
  std::vector<Eigen::Isometry3d> out;
  kinematics::Joints q;
  while (static_cast<int>(out.size()) < n) {
    for (int j = 0; j < 6; ++j) {
      std::uniform_real_distribution<double> u(m.q_min_rad[j], m.q_max_rad[j]);
      q[j] = u(rng);
    }
    out.push_back(kinematics::ForwardKinematics(m, q));
  }
  return out;
}

void IkPerPose(benchmark::State& state, const kinematics::OpwModel& m) {
  const auto poses = RandomFlangePoses(m, 4096);
  kinematics::IkSolutions sol;
  kinematics::Selection sel;
  const kinematics::SelectOptions opt;
  kinematics::Joints prev = kinematics::Joints::Zero();
  std::size_t i = 0;
  for (auto _ : state) {
    kinematics::InverseKinematicsNearest(m, poses[i++ & 4095], prev, opt, &sol,
                                         &sel);
    benchmark::DoNotOptimize(sel);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_IkNearestRx160(benchmark::State& state) {
  IkPerPose(state, kinematics::Rx160());
}
void BM_IkNearestTx90Xl(benchmark::State& state) {
  IkPerPose(state, kinematics::Tx90Xl());
}
BENCHMARK(BM_IkNearestRx160);
BENCHMARK(BM_IkNearestTx90Xl);

// The tube section 250 mm × all round at 0.75 mm step and sampling:
// 334 × 1047 = 349,698 points.
const std::vector<cell::ScanPoint>& TubePoints() {
  static const std::vector<cell::ScanPoint> points = [] {
    const cell::PartDimensions tube = cell::PaperTubeDimensions();
    const auto raw = cell::testing::TubeRaster(
        tube, 1200, 1450, 0, 3.14159265358979323846 * 250 - 0.75, 0.75, 0.75);
    return cell::testing::Frames(raw, 25, true);
  }();
  return points;
}

void BM_TubePathPairAndSolve(benchmark::State& state) {
  const cell::CellModel model =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  const auto& points = TubePoints();
  for (auto _ : state) {
    cell::DualTrajectory tr = cell::PairAndSolve(
        model, points,
        {.parallel =
             jobs::CoresParallelism(static_cast<std::size_t>(state.range(0)))});
    benchmark::DoNotOptimize(tr.points.data());
  }
  state.counters["points"] = static_cast<double>(points.size());
  state.counters["us_per_point"] =
      benchmark::Counter(static_cast<double>(points.size()) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate |
                             benchmark::Counter::kInvert);
}
BENCHMARK(BM_TubePathPairAndSolve)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

void BM_TubePathChecks(benchmark::State& state) {
  const cell::CellModel model =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  const auto& points = TubePoints();
  const cell::DualTrajectory tr = cell::PairAndSolve(model, points);
  cell::CheckOptions options;
  options.parallel =
      jobs::CoresParallelism(static_cast<std::size_t>(state.range(0)));
  bool feasible = false;
  for (auto _ : state) {
    const cell::FeasibilityReport r = cell::CheckTrajectory(model, tr, options);
    feasible = r.feasible();
    benchmark::DoNotOptimize(r.min_clearance_mm);
  }
  state.counters["points"] = static_cast<double>(points.size());
  state.counters["feasible"] = feasible ? 1 : 0;
  state.counters["us_per_point"] =
      benchmark::Counter(static_cast<double>(points.size()) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate |
                             benchmark::Counter::kInvert);
}
BENCHMARK(BM_TubePathChecks)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->Iterations(2);

// Everything a plan-only job does after post-processing.
void BM_TubePathTotal(benchmark::State& state) {
  const cell::CellModel model =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  const auto& points = TubePoints();
  for (auto _ : state) {
    const cell::DualTrajectory tr = cell::PairAndSolve(model, points);
    const cell::FeasibilityReport r = cell::CheckTrajectory(model, tr);
    benchmark::DoNotOptimize(r.min_clearance_mm);
  }
  state.counters["us_per_point"] =
      benchmark::Counter(static_cast<double>(points.size()) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate |
                             benchmark::Counter::kInvert);
}
BENCHMARK(BM_TubePathTotal)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
