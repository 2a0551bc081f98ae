#pragma once

// The engine runs independent tasks through a runner its caller lends it
// (engine/geometry/parallel.h); the server's runs them on threads.

#include <cstddef>

#include "engine/geometry/parallel.h"

namespace utcell::server {

/// A TaskRunner on threads: task 0 on the calling thread, each other task on
/// a thread started for the call, every task once. A thread that cannot be
/// started leaves its task, and those after it, to the calling thread. When
/// tasks throw, all still run to their end, and the lowest-numbered task's
/// exception is rethrown. Never throws otherwise.
TaskRunner ThreadRunner();

/// `width` tasks at once on ThreadRunner (0: one per core, at most 8).
Parallelism CoresParallelism(std::size_t width = 0);

}  // namespace utcell::server
