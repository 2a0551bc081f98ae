// Cell benchmarks: IK per pose for each arm (all eight branches plus the
// nearest-branch selection), and a 349 k-point dual-robot tube path (pairing,
// IK with selection for both arms, then every check including collisions),
// whole or a block at a time as the planner does it.

#include <benchmark/benchmark.h>

#include <algorithm>
#include <optional>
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

// The planner's second pass over the tube (server/jobs/plan_pipeline.cc), a
// block of 4096 points at a time: pair and solve a block (both arms on the
// cores lent), then check it (collisions on the cores lent). Arg 0: the
// blocks one after the other; arg 1: pairing of a block on a thread of its
// own beside the checks of the block before (jobs::RunPiped), as the planner
// does on two cores. The report is the same either way.
void BM_TubePathBlocksPiped(benchmark::State& state) {
  const cell::CellModel model =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  const auto& points = TubePoints();
  const std::size_t n = points.size();
  constexpr std::size_t kBlock = 4096;
  const bool piped = state.range(0) != 0;
  double min_clearance = 0;
  for (auto _ : state) {
    cell::PathPairing pairing(model, n, {.parallel = jobs::CoresParallelism()});
    for (const cell::ScanPoint& p : points) pairing.Survey(p);
    std::optional<cell::TrajectoryChecker> checker;
    const auto fill = [&](std::vector<cell::PairedPoint>& block,
                          std::size_t first) {
      block.resize(std::min(kBlock, n - first));
      for (std::size_t i = 0; i < block.size(); ++i)
        block[i].point = points[first + i];
      pairing.Solve(block);
    };
    const auto check = [&](const std::vector<cell::PairedPoint>& block) {
      if (!checker)
        checker.emplace(
            model, pairing.header(),
            cell::CheckOptions{.parallel = jobs::CoresParallelism()});
      checker->Check(block);
    };
    std::vector<std::vector<cell::PairedPoint>> blocks(2);
    const bool ran =
        piped && jobs::RunPiped(
                     jobs::CoresParallelism(), blocks.size(),
                     [&](jobs::BlockPipe& pipe) {
                       for (std::size_t first = 0; first < n; first += kBlock) {
                         const std::size_t slot = pipe.Acquire();
                         fill(blocks[slot], first);
                         pipe.Publish(slot);
                       }
                     },
                     [&](jobs::BlockPipe& pipe) {
                       std::size_t slot = 0;
                       while (pipe.Next(&slot)) {
                         check(blocks[slot]);
                         pipe.Release(slot);
                       }
                     });
    if (!ran) {
      for (std::size_t first = 0; first < n; first += kBlock) {
        fill(blocks[0], first);
        check(blocks[0]);
      }
    }
    min_clearance = checker->Finish().min_clearance_mm;
    benchmark::DoNotOptimize(min_clearance);
  }
  state.counters["min_clearance_mm"] = min_clearance;
  state.counters["us_per_point"] =
      benchmark::Counter(static_cast<double>(n) * 1e-6,
                         benchmark::Counter::kIsIterationInvariantRate |
                             benchmark::Counter::kInvert);
}
BENCHMARK(BM_TubePathBlocksPiped)
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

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
