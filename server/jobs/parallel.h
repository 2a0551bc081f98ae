#pragma once

// The engine runs independent tasks through a runner its caller lends it
// (engine/core/parallel.h); the server's runs them on threads.

#include <cstddef>
#include <functional>

#include "engine/core/parallel.h"

namespace utcell::jobs {

/// A TaskRunner on threads: task 0 on the calling thread, each other task on
/// a thread started for the call, every task once. A thread that cannot be
/// started leaves its task, and those after it, to the calling thread. When
/// tasks throw, all still run to their end, and the lowest-numbered task's
/// exception is rethrown. Never throws otherwise.
TaskRunner ThreadRunner();

/// `width` tasks at once on ThreadRunner (0: one per core, at most 8).
Parallelism CoresParallelism(std::size_t width = 0);

/// A pass over blocks 0 … n − 1 whose results must be combined in block
/// order (floating-point sums, so that they do not depend on the number of
/// cores), with at most one block's result per worker in memory. Up to
/// `cores.width` workers (never more than n) claim the blocks in order;
/// produce(worker, block) runs on the worker's thread, several at once for
/// different blocks, and leaves the block's result in state of the worker's
/// own (`worker` < the width: a per-thread buffer or database connection);
/// consume(worker, block) then runs on the same thread, one call at a time,
/// block after block, and may read that state until it returns. A worker
/// whose block is next waits only for the consume before it. When a call
/// throws, no block starts after it, those under way finish, and the first
/// exception is rethrown. With one worker (or threads that cannot be
/// started, ThreadRunner) the blocks run in order on the calling thread.
void RunInBlockOrder(
    const Parallelism& cores, std::size_t n,
    const std::function<void(std::size_t worker, std::size_t block)>& produce,
    const std::function<void(std::size_t worker, std::size_t block)>& consume);

}  // namespace utcell::jobs
