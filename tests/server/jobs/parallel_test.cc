#include "server/jobs/parallel.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>
#include <vector>

namespace utcell::jobs {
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

// Five tasks through `run`, tasks 1 and 3 throwing: every other task runs
// to its end before the lowest-numbered task's exception comes back.
void ExpectTheLowestTasksExceptionAfterEveryTaskIsDone(const TaskRunner& run) {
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

TEST(ThreadRunner, RethrowsAfterEveryTaskIsDone) {
  ExpectTheLowestTasksExceptionAfterEveryTaskIsDone(ThreadRunner());
}

// Every task once, task 0 on the caller's thread, the others on the
// helpers or the caller; without helpers all on the caller, in order.
TEST(HelperPool, RunsEveryTaskOnceTheFirstOnTheCallersThread) {
  for (const std::size_t helpers : {0u, 1u, 3u}) {
    HelperPool pool(helpers);
    EXPECT_EQ(pool.helpers(), helpers);
    const Parallelism cores = pool.parallelism(2);
    EXPECT_EQ(cores.width, 2u);
    for (int round = 0; round < 20; ++round) {
      for (const std::size_t n : {0u, 1u, 2u, 7u}) {
        std::vector<std::atomic<int>> runs(n);
        std::mutex mutex;
        std::vector<std::size_t> on_caller;
        std::set<std::thread::id> ids;
        const std::thread::id caller = std::this_thread::get_id();
        cores.run(n, [&](std::size_t k) {
          ++runs[k];
          const std::lock_guard<std::mutex> lock(mutex);
          ids.insert(std::this_thread::get_id());
          if (std::this_thread::get_id() == caller) on_caller.push_back(k);
        });
        for (std::size_t k = 0; k < n; ++k) ASSERT_EQ(runs[k].load(), 1) << k;
        if (n > 0) {
          ASSERT_FALSE(on_caller.empty());
          EXPECT_EQ(on_caller.front(), 0u);
        }
        if (helpers == 0) {
          std::vector<std::size_t> all(n);
          for (std::size_t k = 0; k < n; ++k) all[k] = k;
          EXPECT_EQ(on_caller, all);
        }
        EXPECT_LE(ids.size(), helpers + 1);
      }
    }
  }
}

TEST(HelperPool, RethrowsTheLowestTasksExceptionAfterEveryTaskIsDone) {
  HelperPool pool(2);
  const Parallelism cores = pool.parallelism(3);
  ExpectTheLowestTasksExceptionAfterEveryTaskIsDone(cores.run);
  // The pool still runs calls after one threw.
  std::atomic<int> sum = 0;
  cores.run(4, [&](std::size_t k) { sum += static_cast<int>(k); });
  EXPECT_EQ(sum.load(), 6);
}

// A call whose helper is busy with another thread's task runs its own tasks
// itself instead of waiting: here the only helper holds the other call's
// task until this call has returned.
TEST(HelperPool, ACallDoesNotWaitForAHelperBusyWithAnotherCall) {
  HelperPool pool(1);
  const Parallelism cores = pool.parallelism(2);
  std::atomic<bool> held = false, released = false, timed_out = false;
  std::thread other([&] {
    cores.run(2, [&](std::size_t k) {
      if (k == 0) {
        // Busy until task 1 has started: on the helper, then.
        while (!held) std::this_thread::sleep_for(std::chrono::milliseconds(1));
        return;
      }
      held = true;
      const auto give_up =
          std::chrono::steady_clock::now() + std::chrono::seconds(10);
      while (!released) {
        if (std::chrono::steady_clock::now() > give_up) {
          timed_out = true;
          return;
        }
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    });
  });
  // Until the helper holds the other call's task 1.
  while (!held) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::vector<std::thread::id> ran(3);
  cores.run(3, [&](std::size_t k) { ran[k] = std::this_thread::get_id(); });
  released = true;
  other.join();
  EXPECT_FALSE(timed_out);
  for (const std::thread::id id : ran)
    EXPECT_EQ(id, std::this_thread::get_id());
}

// Many calls from two threads at once: every task of each runs once.
TEST(HelperPool, CallsFromSeveralThreadsAtOnceEachRunEveryTaskOnce) {
  HelperPool pool(1);
  const Parallelism cores = pool.parallelism(2);
  const auto calls = [&](int seed, std::atomic<long>* total) {
    for (int i = 0; i < 500; ++i) {
      const std::size_t n = 1 + static_cast<std::size_t>((seed + i) % 4);
      std::vector<std::atomic<int>> runs(n);
      cores.run(n, [&](std::size_t k) { ++runs[k]; });
      for (std::size_t k = 0; k < n; ++k) {
        if (runs[k].load() != 1) return;
        ++*total;
      }
    }
  };
  std::atomic<long> a = 0, b = 0;
  std::thread other(calls, 1, &b);
  calls(2, &a);
  other.join();
  long want_a = 0, want_b = 0;
  for (int i = 0; i < 500; ++i) {
    want_a += 1 + (2 + i) % 4;
    want_b += 1 + (1 + i) % 4;
  }
  EXPECT_EQ(a.load(), want_a);
  EXPECT_EQ(b.load(), want_b);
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

// Blocks are consumed in order, one at a time, each from the state its own
// produce left in its worker's slot, whatever order the produces finish in.
TEST(RunInBlockOrder, ConsumesInBlockOrderFromTheWorkersOwnState) {
  for (const std::size_t width : {1u, 2u, 3u, 8u}) {
    for (const std::size_t n : {0u, 1u, 2u, 5u, 40u}) {
      const Parallelism cores = CoresParallelism(width);
      std::vector<std::size_t> slot(width, 999);
      std::vector<std::size_t> consumed;
      std::atomic<int> consuming{0};
      std::atomic<std::size_t> max_worker{0};
      RunInBlockOrder(
          cores, n,
          [&](std::size_t worker, std::size_t block) {
            // Later blocks often finish first.
            if (block % 3 == 0)
              std::this_thread::sleep_for(std::chrono::milliseconds(2));
            slot[worker] = block;
            std::size_t seen = max_worker.load();
            while (worker > seen &&
                   !max_worker.compare_exchange_weak(seen, worker)) {
            }
          },
          [&](std::size_t worker, std::size_t block) {
            EXPECT_EQ(++consuming, 1);  // never two at once
            EXPECT_EQ(slot[worker], block);
            consumed.push_back(block);
            --consuming;
          });
      std::vector<std::size_t> expected(n);
      for (std::size_t b = 0; b < n; ++b) expected[b] = b;
      EXPECT_EQ(consumed, expected) << width << " workers, " << n << " blocks";
      EXPECT_LT(max_worker.load(),
                std::max<std::size_t>(std::min(width, n), 1));
    }
  }
}

// The runner may run the workers one after another (ThreadRunner does when
// no thread can be started): the first takes every block, nothing waits
// forever.
TEST(RunInBlockOrder, FinishesWhenTheWorkersRunOneAfterAnother) {
  Parallelism sequential;
  sequential.width = 4;
  sequential.run = [](std::size_t n,
                      const std::function<void(std::size_t)>& task) {
    for (std::size_t k = n; k-- > 0;) task(k);  // the last worker first
  };
  std::vector<std::size_t> consumed, workers;
  RunInBlockOrder(
      sequential, 10, [](std::size_t, std::size_t) {},
      [&](std::size_t worker, std::size_t block) {
        consumed.push_back(block);
        workers.push_back(worker);
      });
  EXPECT_EQ(consumed, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
  EXPECT_EQ(std::count(workers.begin(), workers.end(), 3u), 10);
}

// An exception in a produce or a consume stops the pass without a hang: no
// block starts after it, no later block is consumed, and it is rethrown. A
// consume's exception comes after every earlier block's consume (they run in
// order); a produce's may come while an earlier block still waits for its
// turn, which is then not consumed: what was consumed is a prefix.
TEST(RunInBlockOrder, AnExceptionStopsThePassAndIsRethrown) {
  for (const bool in_consume : {false, true}) {
    std::atomic<std::size_t> produced{0};
    std::vector<std::size_t> consumed;
    try {
      RunInBlockOrder(
          CoresParallelism(3), 1000,
          [&](std::size_t, std::size_t block) {
            ++produced;
            if (!in_consume && block == 7) throw std::runtime_error("block 7");
          },
          [&](std::size_t, std::size_t block) {
            if (in_consume && block == 7) throw std::runtime_error("block 7");
            consumed.push_back(block);
          });
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_STREQ(e.what(), "block 7");
    }
    if (in_consume) {
      EXPECT_EQ(consumed, (std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6}));
    } else {
      EXPECT_LE(consumed.size(), 7u);
      for (std::size_t k = 0; k < consumed.size(); ++k)
        EXPECT_EQ(consumed[k], k);
    }
    // The workers under way when it failed finish their block, no more.
    EXPECT_LE(produced.load(), 7u + 1u + 3u) << in_consume;
  }
}

// The consumer gets every block the producer published, in order, through
// the pipe's slots, never more than `slots` of them filled or being filled
// at once, whatever the number of slots and of blocks.
TEST(RunPiped, TheConsumerSeesTheProducersBlocksInOrder) {
  for (const std::size_t slots : {1u, 2u, 3u}) {
    for (const std::size_t n : {0u, 1u, 2u, 7u, 1000u}) {
      std::vector<std::size_t> buffer(slots);
      std::vector<std::size_t> consumed;
      std::atomic<int> held{0};
      std::atomic<int> max_held{0};
      const bool ran = RunPiped(
          CoresParallelism(2), slots,
          [&](BlockPipe& pipe) {
            for (std::size_t block = 0; block < n; ++block) {
              const std::size_t slot = pipe.Acquire();
              const int h = ++held;
              int m = max_held.load();
              while (h > m && !max_held.compare_exchange_weak(m, h)) {
              }
              buffer[slot] = block;
              pipe.Publish(slot);
            }
          },
          [&](BlockPipe& pipe) {
            std::size_t slot = 0;
            while (pipe.Next(&slot)) {
              consumed.push_back(buffer[slot]);
              --held;
              pipe.Release(slot);
            }
          });
      ASSERT_TRUE(ran);
      ASSERT_EQ(consumed.size(), n) << slots;
      for (std::size_t k = 0; k < n; ++k) EXPECT_EQ(consumed[k], k);
      EXPECT_LE(max_held.load(), static_cast<int>(slots));
    }
  }
}

// With one core lent nothing runs: the caller does the work itself.
TEST(RunPiped, OneCoreLeavesTheWorkToTheCaller) {
  bool produced = false, consumed = false;
  EXPECT_FALSE(RunPiped(
      CoresParallelism(1), 2, [&](BlockPipe&) { produced = true; },
      [&](BlockPipe&) { consumed = true; }));
  EXPECT_FALSE(produced);
  EXPECT_FALSE(consumed);
}

// The producer's exception comes out of the consumer's Next after the blocks
// published before it; the consumer's own exception closes the pipe, ends
// the producer's wait for a slot and is rethrown, without a hang.
TEST(RunPiped, ExceptionsOnEitherSideEndBothAndAreRethrown) {
  std::vector<std::size_t> consumed;
  try {
    RunPiped(
        CoresParallelism(2), 2,
        [&](BlockPipe& pipe) {
          for (std::size_t block = 0;; ++block) {
            if (block == 5) throw std::runtime_error("producer");
            pipe.Publish(pipe.Acquire());
          }
        },
        [&](BlockPipe& pipe) {
          std::size_t slot = 0;
          while (pipe.Next(&slot)) {
            consumed.push_back(consumed.size());
            pipe.Release(slot);
          }
        });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "producer");
  }
  EXPECT_EQ(consumed.size(), 5u);

  std::atomic<std::size_t> published{0};
  try {
    RunPiped(
        CoresParallelism(2), 2,
        [&](BlockPipe& pipe) {
          for (;;) {  // until the pipe closes
            pipe.Publish(pipe.Acquire());
            ++published;
          }
        },
        [&](BlockPipe& pipe) {
          std::size_t slot = 0;
          for (int k = 0; pipe.Next(&slot); ++k) {
            if (k == 3) throw std::runtime_error("consumer");
            pipe.Release(slot);
          }
        });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "consumer");
  }
  EXPECT_GE(published.load(), 4u);
  EXPECT_LE(published.load(), 3u + 2u);
}

}  // namespace
}  // namespace utcell::jobs
