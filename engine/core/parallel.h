#pragma once

// How engine code runs independent tasks at once without threads of its own
// (the engine is pure computation, DESIGN.md): the caller hands it a runner,
// e.g. server::ThreadRunner. Results never depend on the runner.

#include <cstddef>
#include <functional>

namespace utcell {

/// Runs task(k) for every k in [0, n), possibly at the same time, and returns
/// when all are done; when a task throws, the others still finish and one of
/// the exceptions is rethrown. Tasks must not write what another task reads
/// or writes.
using TaskRunner = std::function<void(
    std::size_t n, const std::function<void(std::size_t k)>& task)>;

/// What the engine may run at once: `width` tasks are worth running together
/// (the cores the caller lends it, ≥ 1). With a width of 1 or without `run`,
/// tasks run one after the other on the calling thread.
struct Parallelism {
  std::size_t width = 1;
  TaskRunner run;

  /// task(0 … n − 1) through `run` (width ≥ 2), or in order on this thread.
  /// Throws what a task throws.
  void Run(std::size_t n,
           const std::function<void(std::size_t k)>& task) const {
    if (run && width > 1 && n > 1) {
      run(n, task);
      return;
    }
    for (std::size_t k = 0; k < n; ++k) task(k);
  }
};

}  // namespace utcell
