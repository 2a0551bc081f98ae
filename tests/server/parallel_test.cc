#include "server/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace utcell::server {
namespace {

TEST(ThreadRunner, RunsEveryTaskOnceTheFirstOnTheCallersThread) {
  const TaskRunner run = ThreadRunner();
  for (const std::size_t n : {0u, 1u, 2u, 7u}) {
    std::vector<std::atomic<int>> runs(n);
    std::mutex mutex;
    std::set<std::thread::id> ids;
    std::thread::id first;
    run(n, [&](std::size_t k) {
      ++runs[k];
      const std::lock_guard<std::mutex> lock(mutex);
      ids.insert(std::this_thread::get_id());
      if (k == 0) first = std::this_thread::get_id();
    });
    for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(runs[k].load(), 1) << k;
    if (n > 0) {
      EXPECT_EQ(first, std::this_thread::get_id());
    }
    EXPECT_LE(ids.size(), std::max<std::size_t>(n, 1));
  }
}

// Every task runs to its end before the lowest-numbered task's exception
// comes back.
TEST(ThreadRunner, RethrowsAfterEveryTaskIsDone) {
  const TaskRunner run = ThreadRunner();
  std::vector<std::atomic<int>> done(5);
  try {
    run(5, [&](std::size_t k) {
      if (k == 3) throw std::runtime_error("task 3");
      if (k == 1) throw std::logic_error("task 1");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      ++done[k];
    });
    FAIL() << "no exception";
  } catch (const std::logic_error& e) {
    EXPECT_STREQ(e.what(), "task 1");
  }
  for (const std::size_t k : {0u, 2u, 4u}) EXPECT_EQ(done[k].load(), 1) << k;
}

TEST(CoresParallelism, WidthIsTheCoresOrTheOneAsked) {
  EXPECT_EQ(CoresParallelism(3).width, 3u);
  const Parallelism cores = CoresParallelism();
  EXPECT_GE(cores.width, 1u);
  EXPECT_LE(cores.width, 8u);
  EXPECT_TRUE(static_cast<bool>(cores.run));
  // Width 1 runs in order on the caller's thread, even with a runner.
  std::vector<std::size_t> order;
  const std::thread::id caller = std::this_thread::get_id();
  CoresParallelism(1).Run(4, [&](std::size_t k) {
    EXPECT_EQ(std::this_thread::get_id(), caller);
    order.push_back(k);
  });
  EXPECT_EQ(order, (std::vector<std::size_t>{0, 1, 2, 3}));
}

}  // namespace
}  // namespace utcell::server
