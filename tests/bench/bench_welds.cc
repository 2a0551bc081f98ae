// Trajectory points per second of each weld generator and of the exact
// arc-length method, and a full plan (IK + joint rates) of the seed's branch
// weld.
#include <benchmark/benchmark.h>

#include "engine/kinematics/rrpr.h"
#include "engine/welds/planner.h"
#include "engine/welds/trajectory.h"

namespace {

using namespace utcell::welds;

WeldShape Shape(int i) {
  switch (i) {
    case 0:
      return CircumferentialWeld{.radius_mm = 250.0, .z_mm = -400.0};
    case 1:
      return LongitudinalWeld{.radius_mm = 200.0,
                              .azimuth_rad = 0.5,
                              .z_start_mm = -700.0,
                              .length_mm = 1500.0};
    case 2:
      return ElbowWeld{.radius_mm = 150.0,
                       .bend_radius_mm = 450.0,
                       .z_mm = -300.0,
                       .bend_azimuth_rad = 1.0};
    default:
      return SeedExampleBranchWeld();
  }
}

void BM_Generate(benchmark::State& state) {
  const WeldShape w = Shape(static_cast<int>(state.range(0)));
  MotionSpec m = SeedExampleMeander();
  if (state.range(1) == 0) m.type = MotionType::kSimple;
  m.resolution_mm = 1.0;
  const auto method = static_cast<Reparametrization>(state.range(2));
  std::size_t points = 0;
  for (auto _ : state) {
    const WeldTrajectory t =
        GenerateWeldTrajectory(w, DefaultWeldRange(w), m, method, 10000000);
    points += t.points.size();
    benchmark::DoNotOptimize(t.points.data());
  }
  state.counters["points_per_s"] = benchmark::Counter(
      static_cast<double>(points), benchmark::Counter::kIsRate);
}
// Args: shape (0 circ, 1 long, 2 elbow, 3 branch), meander?, method (0 simp, 1
// taylor, 2 exact).
BENCHMARK(BM_Generate)
    ->Args({0, 0, 2})
    ->Args({0, 1, 2})
    ->Args({1, 0, 2})
    ->Args({1, 1, 2})
    ->Args({2, 0, 2})
    ->Args({2, 1, 2})
    ->Args({3, 0, 0})
    ->Args({3, 0, 1})
    ->Args({3, 0, 2})
    ->Args({3, 1, 1})
    ->Args({3, 1, 2})
    ->Unit(benchmark::kMillisecond);

void BM_ExactAdvance(benchmark::State& state) {
  const Curve c = WeldCurve(SeedExampleBranchWeld());
  double phi = 0.0;
  for (auto _ : state) {
    phi = AdvanceByArcLength(c, phi, 6.0, 6.0, Reparametrization::kExact);
    if (phi > 6.28) phi -= 6.28;
    benchmark::DoNotOptimize(phi);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ExactAdvance);

void BM_PlanSeedBranch(benchmark::State& state) {
  WeldPlanRequest r;
  r.weld = SeedExampleBranchWeld();
  r.motion = SeedExampleMeander();
  r.method = Reparametrization::kExact;
  r.manipulator = DefaultRrprModel();
  std::size_t points = 0;
  for (auto _ : state) {
    const WeldPlan p = PlanWeld(r);
    points += p.plan.size();
    benchmark::DoNotOptimize(p.plan.data());
  }
  state.counters["points_per_s"] = benchmark::Counter(
      static_cast<double>(points), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PlanSeedBranch)->Unit(benchmark::kMillisecond);

void BM_RrprInverse(benchmark::State& state) {
  const utcell::kinematics::RrprModel m = DefaultRrprModel();
  utcell::kinematics::RrprTask x{310.0, 20.0, -600.0, 0.6};
  for (auto _ : state) {
    x(1) += 1e-9;
    benchmark::DoNotOptimize(utcell::kinematics::RrprInverse(m, x));
  }
}
BENCHMARK(BM_RrprInverse);

}  // namespace

BENCHMARK_MAIN();
