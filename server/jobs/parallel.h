#pragma once

// The engine runs independent tasks through a runner its caller lends it
// (engine/core/parallel.h); the server's runs them on threads.

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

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

/// A TaskRunner on helper threads started once, for a pass that runs tasks
/// block after block (a thread started per call costs its start and its
/// exit every time). Its runner may be called from several threads at once:
/// task 0 runs on the calling thread, tasks 1 … n − 1 are queued for the
/// helpers, and the calling thread then runs those of its tasks that no
/// helper has started (so a call never waits for a helper busy with another
/// call's task, and without helpers it runs every task itself). Every task
/// runs once; when tasks throw, all still run to their end, and the
/// lowest-numbered task's exception is rethrown. The pool must outlive the
/// calls of its runner; its destructor joins the helpers.
class HelperPool {
 public:
  /// `helpers` threads (fewer when no more can be started).
  explicit HelperPool(std::size_t helpers);
  ~HelperPool();
  HelperPool(const HelperPool&) = delete;
  HelperPool& operator=(const HelperPool&) = delete;

  /// `width` tasks at once on this pool's runner (0: CoresParallelism's).
  Parallelism parallelism(std::size_t width = 0);
  /// The helpers started.
  std::size_t helpers() const { return threads_.size(); }

 private:
  struct Call;
  struct Item {
    Call* call;
    std::size_t k;
  };
  void Run(std::size_t n, const std::function<void(std::size_t)>& task);
  void Help();

  std::mutex mutex_;
  std::condition_variable work_, done_;
  std::deque<Item> queue_;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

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

/// Buffers handed from a producing thread to a consuming one, in order,
/// through `slots` of them (indices 0 … slots − 1): at most that many filled
/// or being filled at once. The producer takes a free slot (Acquire), fills
/// it and Publishes it; the consumer takes the slots in the order they were
/// published (Next), reads them and Releases them. Either side may end the
/// exchange: the producer with Finish (after its last Publish, or with the
/// exception it failed with), the consumer with Close (when it fails): the
/// producer's waits then end in PipeClosed.
class BlockPipe {
 public:
  /// What Acquire and Publish throw once the consumer has closed the pipe.
  struct PipeClosed {};

  explicit BlockPipe(std::size_t slots);

  /// A free slot, waiting for the consumer to release one. Throws PipeClosed.
  std::size_t Acquire();
  /// Hands `slot`, filled, to the consumer. Throws PipeClosed.
  void Publish(std::size_t slot);
  /// No more slots come: the consumer's Next gives the slots published
  /// before, then rethrows `error` if there is one, else returns false.
  void Finish(std::exception_ptr error = nullptr);

  /// The next slot published into *slot (true), waiting for it; false when
  /// the producer finished and every slot it published was taken; rethrows
  /// the producer's exception after those.
  bool Next(std::size_t* slot);
  /// Gives `slot`, read, back to the producer.
  void Release(std::size_t slot);
  /// The consumer takes no more slots: the producer's Acquire and Publish
  /// throw PipeClosed from now on.
  void Close();

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::size_t> free_, full_;
  bool finished_ = false, closed_ = false;
  std::exception_ptr error_;
};

/// Runs produce(pipe) on a thread of its own and consume(pipe) on the calling
/// thread, the two connected by a BlockPipe of `slots` slots, and returns
/// true when both are done. The producer's pipe is finished for it when it
/// returns or throws (its exception comes out of the consumer's Next); when
/// the consumer throws, the pipe is closed, the producer's thread joined and
/// the consumer's exception rethrown. Returns false without running either
/// when `cores` lends fewer than two or no thread can be started: the caller
/// then does the same work in order on its own thread.
bool RunPiped(const Parallelism& cores, std::size_t slots,
              const std::function<void(BlockPipe& pipe)>& produce,
              const std::function<void(BlockPipe& pipe)>& consume);

}  // namespace utcell::jobs
