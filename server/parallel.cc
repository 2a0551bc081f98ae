#include "server/parallel.h"

#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace utcell::server {

TaskRunner ThreadRunner() {
  return [](std::size_t n, const std::function<void(std::size_t)>& task) {
    if (n == 0) return;
    std::vector<std::exception_ptr> errors(n);
    const auto guarded = [&](std::size_t k) {
      try {
        task(k);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    };
    std::vector<std::thread> threads;
    std::size_t next = 1;  // tasks [1, next) have a thread
    try {
      threads.reserve(n - 1);
      for (; next < n; ++next) threads.emplace_back(guarded, next);
    } catch (...) {
      // No memory or no thread: the calling thread takes the rest.
    }
    guarded(0);
    for (std::size_t k = next; k < n; ++k) guarded(k);
    for (std::thread& t : threads) t.join();
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
  };
}

Parallelism CoresParallelism(std::size_t width) {
  if (width == 0)
    width = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 8);
  return {width, ThreadRunner()};
}

}  // namespace utcell::server
