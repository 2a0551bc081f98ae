#include "server/jobs/parallel.h"

#include <algorithm>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace utcell::jobs {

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

struct HelperPool::Call {
  const std::function<void(std::size_t)>* task;
  std::vector<std::exception_ptr> errors;
  std::size_t unfinished;  // queued or running tasks 1 … n − 1
  void Guarded(std::size_t k) {
    try {
      (*task)(k);
    } catch (...) {
      errors[k] = std::current_exception();
    }
  }
};

HelperPool::HelperPool(std::size_t helpers) {
  try {
    threads_.reserve(helpers);
    for (std::size_t i = 0; i < helpers; ++i)
      threads_.emplace_back([this] { Help(); });
  } catch (...) {
    // No memory or no thread: the callers run the tasks the helpers would.
  }
}

HelperPool::~HelperPool() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  work_.notify_all();
  for (std::thread& t : threads_) t.join();
}

Parallelism HelperPool::parallelism(std::size_t width) {
  if (width == 0) width = CoresParallelism().width;
  return {width,
          [this](std::size_t n, const std::function<void(std::size_t)>& task) {
            Run(n, task);
          }};
}

void HelperPool::Help() {
  std::unique_lock lock(mutex_);
  for (;;) {
    work_.wait(lock, [&] { return stopping_ || !queue_.empty(); });
    if (queue_.empty()) return;  // stopping, nothing left
    const Item item = queue_.front();
    queue_.pop_front();
    lock.unlock();
    item.call->Guarded(item.k);
    lock.lock();
    --item.call->unfinished;
    done_.notify_all();
  }
}

void HelperPool::Run(std::size_t n,
                     const std::function<void(std::size_t)>& task) {
  if (n == 0) return;
  Call call{&task, std::vector<std::exception_ptr>(n), n - 1};
  if (n > 1) {
    {
      std::lock_guard lock(mutex_);
      for (std::size_t k = 1; k < n; ++k) queue_.push_back({&call, k});
    }
    work_.notify_all();
  }
  call.Guarded(0);
  std::unique_lock lock(mutex_);
  // This call's tasks that no helper took, in order, on this thread.
  for (auto it = queue_.begin(); it != queue_.end();) {
    if (it->call != &call) {
      ++it;
      continue;
    }
    const std::size_t k = it->k;
    queue_.erase(it);
    lock.unlock();
    call.Guarded(k);
    lock.lock();
    --call.unfinished;
    it = queue_.begin();
  }
  done_.wait(lock, [&] { return call.unfinished == 0; });
  lock.unlock();
  for (const std::exception_ptr& e : call.errors)
    if (e) std::rethrow_exception(e);
}

void RunInBlockOrder(
    const Parallelism& cores, std::size_t n,
    const std::function<void(std::size_t worker, std::size_t block)>& produce,
    const std::function<void(std::size_t worker, std::size_t block)>& consume) {
  if (n == 0) return;
  std::mutex mutex;
  std::condition_variable turn;
  std::size_t next_block = 0;    // the next block to claim
  std::size_t next_consume = 0;  // the block whose consume runs next
  bool failed = false;
  std::exception_ptr error;
  const auto fail = [&](std::exception_ptr e) {
    std::lock_guard lock(mutex);
    if (!failed) error = e;
    failed = true;
    turn.notify_all();
  };
  // A worker claims blocks in order, so a block it waits to consume has a
  // predecessor that another running worker holds (or that it consumed
  // itself): the waits always end, even when the runner runs the workers
  // one after another.
  const auto work = [&](std::size_t worker) {
    for (;;) {
      std::size_t block;
      {
        std::lock_guard lock(mutex);
        if (failed || next_block == n) return;
        block = next_block++;
      }
      try {
        produce(worker, block);
        {
          std::unique_lock lock(mutex);
          turn.wait(lock, [&] { return failed || next_consume == block; });
          if (failed) return;
        }
        // The turn is this worker's until it advances next_consume.
        consume(worker, block);
        {
          std::lock_guard lock(mutex);
          ++next_consume;
        }
        turn.notify_all();
      } catch (...) {
        fail(std::current_exception());
        return;
      }
    }
  };
  const std::size_t workers =
      std::min(std::max<std::size_t>(cores.width, 1), n);
  cores.Run(workers, work);
  if (error) std::rethrow_exception(error);
}

BlockPipe::BlockPipe(std::size_t slots) {
  for (std::size_t k = 0; k < std::max<std::size_t>(slots, 1); ++k)
    free_.push_back(k);
}

std::size_t BlockPipe::Acquire() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return closed_ || !free_.empty(); });
  if (closed_) throw PipeClosed{};
  const std::size_t slot = free_.front();
  free_.pop_front();
  return slot;
}

void BlockPipe::Publish(std::size_t slot) {
  {
    std::lock_guard lock(mutex_);
    if (closed_) throw PipeClosed{};
    full_.push_back(slot);
  }
  changed_.notify_all();
}

void BlockPipe::Finish(std::exception_ptr error) {
  {
    std::lock_guard lock(mutex_);
    finished_ = true;
    error_ = error;
  }
  changed_.notify_all();
}

bool BlockPipe::Next(std::size_t* slot) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return finished_ || !full_.empty(); });
  if (!full_.empty()) {
    *slot = full_.front();
    full_.pop_front();
    return true;
  }
  if (error_) std::rethrow_exception(error_);
  return false;
}

void BlockPipe::Release(std::size_t slot) {
  {
    std::lock_guard lock(mutex_);
    free_.push_back(slot);
  }
  changed_.notify_all();
}

void BlockPipe::Close() {
  {
    std::lock_guard lock(mutex_);
    closed_ = true;
  }
  changed_.notify_all();
}

bool RunPiped(const Parallelism& cores, std::size_t slots,
              const std::function<void(BlockPipe& pipe)>& produce,
              const std::function<void(BlockPipe& pipe)>& consume) {
  if (cores.width < 2) return false;
  BlockPipe pipe(slots);
  std::thread producer;
  try {
    producer = std::thread([&] {
      try {
        produce(pipe);
        pipe.Finish();
      } catch (const BlockPipe::PipeClosed&) {
        pipe.Finish();
      } catch (...) {
        pipe.Finish(std::current_exception());
      }
    });
  } catch (...) {
    return false;  // no thread: the caller's own thread does it all
  }
  try {
    consume(pipe);
  } catch (...) {
    pipe.Close();
    producer.join();
    throw;
  }
  // A consumer that returned early leaves nothing to wait for.
  pipe.Close();
  producer.join();
  return true;
}

}  // namespace utcell::jobs
