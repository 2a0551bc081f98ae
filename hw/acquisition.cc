#include "hw/acquisition.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <ctime>
#include <deque>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "engine/core/errors.h"
#include "hw/motion.h"

namespace utcell::hw {
namespace {

double ThreadCpuS() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) +
         1e-9 * static_cast<double>(ts.tv_nsec);
}

double SteadyS() {
  return std::chrono::duration<double>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

struct Chunk {
  std::uint64_t sequence = 0;  // place in the run: the sink's order
  std::vector<Record> records;
  std::vector<std::int16_t> samples;
  std::size_t count = 0;
  std::unique_ptr<PreparedChunk> prepared;  // the sink's, kept with the buffer
  // Set by the worker that completed the chunk.
  std::uint64_t saturated = 0;
  std::uint64_t no_signal = 0;
  std::exception_ptr device_error;  // the digitizer threw at record `count`
  std::string sink_error;           // the sink's Prepare threw
};

// Bounded hand-over of chunk buffers between the three stages. The loop
// fills a free buffer and queues it; a worker completes the oldest queued
// one; the sink takes completed ones strictly in the loop's order. At most
// `max_buffers` exist; the loop waits for a free one (back-pressure). After
// Fail every stage stops taking work.
class ChunkPipe {
 public:
  ChunkPipe(std::size_t max_buffers, std::size_t records, std::size_t samples)
      : max_buffers_(max_buffers), records_(records), samples_(samples) {}

  Chunk* AcquireFree() {
    std::unique_lock lock(mutex_);
    auto ready = [&] {
      return failed_ || !free_.empty() || all_.size() < max_buffers_;
    };
    Wait(lock, ready, &loop_wait_s_);
    if (failed_) return nullptr;
    if (free_.empty()) {
      auto c = std::make_unique<Chunk>();
      c->records.resize(records_);
      c->samples.resize(records_ * samples_);
      free_.push_back(c.get());
      all_.push_back(std::move(c));
    }
    Chunk* c = free_.back();
    free_.pop_back();
    c->count = 0;
    c->saturated = c->no_signal = 0;
    c->device_error = nullptr;
    c->sink_error.clear();
    return c;
  }
  void PushFilled(Chunk* c) {
    {
      std::lock_guard lock(mutex_);
      c->sequence = pushed_++;
      filled_.push_back(c);
    }
    cv_.notify_all();
  }
  // The oldest filled chunk; nullptr when there is no more work.
  Chunk* PopFilled(double* wait_s) {
    std::unique_lock lock(mutex_);
    auto ready = [&] { return failed_ || closed_ || !filled_.empty(); };
    Wait(lock, ready, wait_s);
    if (failed_ || filled_.empty()) return nullptr;
    Chunk* c = filled_.front();
    filled_.pop_front();
    return c;
  }
  void PushDone(Chunk* c) {
    {
      std::lock_guard lock(mutex_);
      done_.push_back(c);
    }
    cv_.notify_all();
  }
  // The next chunk in the loop's order once completed; nullptr at the end or
  // on a failure, and when none is ready after `idle_s` of waiting (then
  // *idle is true).
  Chunk* PopNextDone(double idle_s, bool* idle) {
    std::unique_lock lock(mutex_);
    *idle = false;
    auto next = [&]() -> std::vector<Chunk*>::iterator {
      return std::find_if(done_.begin(), done_.end(), [&](const Chunk* c) {
        return c->sequence == next_sequence_;
      });
    };
    auto ready = [&] {
      return failed_ || next() != done_.end() ||
             (closed_ && next_sequence_ == pushed_);
    };
    if (!Wait(lock, ready, &sink_wait_s_, idle_s)) {
      *idle = true;
      return nullptr;
    }
    if (failed_) return nullptr;
    const auto it = next();
    if (it == done_.end()) return nullptr;
    Chunk* c = *it;
    done_.erase(it);
    ++next_sequence_;
    return c;
  }
  void Release(Chunk* c) {
    {
      std::lock_guard lock(mutex_);
      free_.push_back(c);
    }
    cv_.notify_all();
  }
  void Close() {
    {
      std::lock_guard lock(mutex_);
      closed_ = true;
    }
    cv_.notify_all();
  }
  void Fail(std::string message, std::exception_ptr device_error = nullptr) {
    {
      std::lock_guard lock(mutex_);
      if (!failed_) {
        error_ = std::move(message);
        device_error_ = device_error;
      }
      failed_ = true;
    }
    cv_.notify_all();
  }
  bool failed() {
    std::lock_guard lock(mutex_);
    return failed_;
  }
  std::string error() {
    std::lock_guard lock(mutex_);
    return error_;
  }
  std::exception_ptr device_error() {
    std::lock_guard lock(mutex_);
    return device_error_;
  }
  std::size_t buffers() {
    std::lock_guard lock(mutex_);
    return all_.size();
  }
  double loop_wait_s() {
    std::lock_guard lock(mutex_);
    return loop_wait_s_;
  }
  double sink_wait_s() {
    std::lock_guard lock(mutex_);
    return sink_wait_s_;
  }

 private:
  // Waits until ready(), adding the time waited to *wait_s; false when
  // `timeout_s` passed first.
  template <typename Ready>
  bool Wait(std::unique_lock<std::mutex>& lock, Ready ready, double* wait_s,
            double timeout_s = std::numeric_limits<double>::infinity()) {
    if (ready()) return true;
    const double t0 = SteadyS();
    bool woke = true;
    if (std::isinf(timeout_s)) {
      cv_.wait(lock, ready);
    } else {
      woke =
          cv_.wait_for(lock, std::chrono::duration<double>(timeout_s), ready);
    }
    *wait_s += SteadyS() - t0;
    return woke;
  }

  std::mutex mutex_;
  std::condition_variable cv_;
  std::size_t max_buffers_, records_, samples_;
  std::vector<std::unique_ptr<Chunk>> all_;
  std::vector<Chunk*> free_;
  std::deque<Chunk*> filled_;
  std::vector<Chunk*> done_;
  std::uint64_t pushed_ = 0;
  std::uint64_t next_sequence_ = 0;
  bool closed_ = false;
  bool failed_ = false;
  std::string error_;
  std::exception_ptr device_error_;
  double loop_wait_s_ = 0.0;
  double sink_wait_s_ = 0.0;
};

// The record of a trigger as the board and pulser saw it (the loop's part);
// the workers add the planned (u, v), the poses and the A-scan
// (CompleteChunk). EventOf gives the trigger back from it, so a chunk holds
// records only.
Record RecordOf(const TriggerEvent& e, bool fired) {
  Record r;
  r.index = e.sequence;
  r.time_s = e.time_s;
  r.master_position = e.master_position;
  r.line = e.line;
  r.q_master = e.q_master;
  r.q_slave = e.q_slave;
  r.positioner_rad = e.positioner_rad;
  r.merged_increments = e.merged_increments;
  if (e.merged_increments > 0) r.flags |= kRecordMergedIncrements;
  if (!e.pulse_delivered) {
    r.flags |= kRecordMissedTrigger;
  } else if (!fired) {
    r.flags |= kRecordPrfLimited;
  }
  return r;
}

TriggerEvent EventOf(const Record& r) {
  TriggerEvent e;
  e.sequence = r.index;
  e.time_s = r.time_s;
  e.q_master = r.q_master;
  e.q_slave = r.q_slave;
  e.positioner_rad = r.positioner_rad;
  e.master_position = r.master_position;
  e.line = r.line;
  e.merged_increments = r.merged_increments;
  e.pulse_delivered = (r.flags & kRecordMissedTrigger) == 0;
  return e;
}

// A worker's part of a chunk: tool poses, A-scans, then the sink's Prepare
// (the loop has looked up the planned (u, v)). A digitizer error truncates the
// chunk before the record it failed on and is kept for the sink thread, which
// reports it in order.
void CompleteChunk(const ScanJob& job, Digitizer& digitizer,
                   const RecordSink& sink, std::size_t n, Chunk& c) {
  for (std::size_t i = 0; i < c.count; ++i) {
    Record& r = c.records[i];
    r.X_WTM = MasterToolPose(*job.motion, r.q_master, r.positioner_rad);
    r.X_WTS = SlaveToolPose(*job.motion, r.q_slave, r.positioner_rad);
    const std::span<std::int16_t> samples(c.samples.data() + i * n, n);
    if (!r.has_ascan()) {
      std::fill(samples.begin(), samples.end(), std::int16_t{0});
      continue;
    }
    AcquisitionInfo info;
    try {
      info = digitizer.Acquire(EventOf(r), samples);
    } catch (...) {
      c.device_error = std::current_exception();
      c.count = i;
      break;
    }
    r.saturated_samples = info.saturated_samples;
    r.min_count = info.min_count;
    r.max_count = info.max_count;
    if (info.saturated) {
      r.flags |= kRecordSaturated;
      ++c.saturated;
    }
    if (!info.signal) {
      r.flags |= kRecordNoSignal;
      ++c.no_signal;
    }
  }
  if (c.count == 0) return;
  try {
    sink.Prepare(std::span<const Record>(c.records.data(), c.count),
                 std::span<const std::int16_t>(c.samples.data(), c.count * n),
                 c.prepared);
  } catch (const std::exception& e) {
    c.sink_error = e.what();
  } catch (...) {
    c.sink_error = "unknown error";
  }
}

bool Final(ControllerState s) {
  return s == ControllerState::kFinished || s == ControllerState::kStopped ||
         s == ControllerState::kFaulted;
}

}  // namespace

std::size_t AcquisitionWorkers(const AcquisitionOptions& options,
                               bool concurrent_acquire) {
  if (!concurrent_acquire) return 1;
  if (options.workers > 0) return options.workers;
  return std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, 8);
}

std::size_t MaxChunkBuffers(const AcquisitionOptions& options,
                            std::size_t workers) {
  return options.queue_chunks + workers + 2;
}

void PlannedSurfacePosition(std::span<const SurfaceWaypoint> track,
                            const ProgramPosition& pos, int* line, double* u_mm,
                            double* v_mm) {
  const int last = static_cast<int>(track.size()) - 1;
  const int i = std::clamp(pos.segment, 0, last);
  const int j = std::min(i + 1, last);
  const SurfaceWaypoint p = SurfaceBetween(track[i], track[j], pos.fraction);
  *line = p.line;
  *u_mm = p.u_mm;
  *v_mm = p.v_mm;
}

AcquisitionResult RunAcquisition(const CellDevices& d, const ScanJob& job,
                                 Clock& clock, RecordSink& sink,
                                 const AcquisitionOptions& options) {
  if (!d.master || !d.slave || !d.board || !d.pulser || !d.digitizer)
    throw InvalidArgument("devices", "every device of the cell is needed");
  if (!job.motion || (!job.programs && !job.window))
    throw InvalidArgument("job", "the job needs its motion and programs");
  if (!job.window && job.track.size() != job.programs->master.q.size())
    throw InvalidArgument(
        "track", "the job's track has " + std::to_string(job.track.size()) +
                     " points, its programs " +
                     std::to_string(job.programs->master.q.size()));
  if (options.chunk_records < 1)
    throw InvalidArgument("chunk_records", "chunk_records must be >= 1");
  if (options.queue_chunks < 1)
    throw InvalidArgument("queue_chunks", "queue_chunks must be >= 1");
  if (!(options.slice_s > 0.0 && options.slice_s <= 10.0))
    throw InvalidArgument("slice_s", "slice_s must lie in (0, 10] s");
  if (options.workers > 64)
    throw InvalidArgument("workers", "workers must lie in [0, 64]");
  if (!(options.sink_idle_s > 0.0 && options.sink_idle_s <= 60.0))
    throw InvalidArgument("sink_idle_s", "sink_idle_s must lie in (0, 60] s");

  d.board->Configure(job.board);
  d.pulser->Configure(job.pulser);
  d.digitizer->Configure(job.digitizer);
  const auto n = static_cast<std::size_t>(d.digitizer->record_samples());
  if (job.window) {
    d.master->Load(job.window, ProgramArm::kMaster);
    d.slave->Load(job.window, ProgramArm::kSlave);
  } else {
    d.master->Load(job.programs->master);
    d.slave->Load(job.programs->slave);
  }

  AcquisitionResult result;
  result.samples_per_record = static_cast<int>(n);
  const std::size_t workers =
      AcquisitionWorkers(options, d.digitizer->concurrent_acquire());
  result.workers = workers;
  ChunkPipe pipe(MaxChunkBuffers(options, workers), options.chunk_records, n);
  // Written by the sink thread / the workers, read after the joins.
  std::uint64_t consumed = 0, saturated = 0, no_signal = 0;
  double sink_cpu_s = 0.0;
  std::vector<double> worker_cpu_s(workers, 0.0), worker_wait_s(workers, 0.0);
  const double wall_start_s = SteadyS();
  const double loop_cpu_start_s = ThreadCpuS();
  std::thread consumer([&] {
    const double cpu0 = ThreadCpuS();
    // What the sink throws fails the scan, in chunk order.
    const auto call_sink = [&](const auto& call) {
      try {
        call();
      } catch (const std::exception& e) {
        pipe.Fail(std::string("record sink: ") + e.what());
      } catch (...) {
        pipe.Fail("record sink: unknown error");
      }
    };
    for (;;) {
      bool idle = false;
      Chunk* c = pipe.PopNextDone(options.sink_idle_s, &idle);
      if (idle) {
        call_sink([&] { sink.Idle(); });
        continue;
      }
      if (c == nullptr) break;
      if (!c->sink_error.empty()) {
        pipe.Fail("record sink: " + c->sink_error);
      } else {
        if (c->count > 0) {
          call_sink([&] {
            sink.ConsumePrepared(
                std::span<const Record>(c->records.data(), c->count),
                std::span<const std::int16_t>(c->samples.data(), c->count * n),
                c->prepared.get());
            consumed += c->count;
            saturated += c->saturated;
            no_signal += c->no_signal;
          });
        }
        if (c->device_error) pipe.Fail("device error", c->device_error);
      }
      pipe.Release(c);
    }
    sink_cpu_s = ThreadCpuS() - cpu0;
  });
  std::vector<std::thread> pool;
  try {
    pool.reserve(workers);
    for (std::size_t w = 0; w < workers; ++w) {
      pool.emplace_back([&, w] {
        const double cpu0 = ThreadCpuS();
        while (Chunk* c = pipe.PopFilled(&worker_wait_s[w])) {
          CompleteChunk(job, *d.digitizer, sink, n, *c);
          pipe.PushDone(c);
        }
        worker_cpu_s[w] = ThreadCpuS() - cpu0;
      });
    }
  } catch (...) {
    // No thread may be left joinable on the way out (~thread would call
    // std::terminate): the ones started see the pipe closed and end.
    pipe.Close();
    for (std::thread& worker : pool) worker.join();
    consumer.join();
    throw;
  }

  // The common start: board armed and both controllers started at t = 0.
  const double t_start = 0.0;
  bool pacing = options.start_record == 0;
  double pace_origin = 0.0;

  std::vector<TriggerEvent> events;
  Chunk* chunk = nullptr;
  double t = t_start;
  auto stop_all = [&](double at) {
    d.master->Stop(at);
    d.slave->Stop(at);
  };
  bool sink_failed = false;
  // A device or model exception must not leave the other threads running:
  // it is caught here, the controllers stopped and the threads joined, then
  // rethrown.
  std::exception_ptr loop_error;
  try {
    // Inside the try: a device that fails to arm or start (a real driver
    // can) must end the threads above like any other device error, and stop
    // a controller that did start.
    d.board->Arm(t_start);
    d.master->Start(t_start);
    d.slave->Start(t_start);
    pace_origin = clock.NowS();
    for (;;) {
      if (options.cancel && options.cancel->load()) {
        stop_all(t);
        result.cancelled = true;
        result.error = "cancelled";
        break;
      }
      const double t_next = t + options.slice_s;
      if (pacing) clock.SleepUntilS(pace_origin + t_next);
      events.clear();
      d.board->Poll(t_next, &events);
      for (const TriggerEvent& e : events) {
        ++result.triggers;
        const bool fired = e.pulse_delivered && d.pulser->Fire(e.time_s);
        if (e.sequence < options.start_record) continue;
        if (!pacing) {
          pacing = true;
          pace_origin = clock.NowS() - t_next;
        }
        if (chunk == nullptr) {
          chunk = pipe.AcquireFree();
          if (chunk == nullptr) {
            sink_failed = true;
            break;
          }
        }
        Record& r = chunk->records[chunk->count] = RecordOf(e, fired);
        // The planned (u, v) here, where the master's position is fresh:
        // a streamed program has dropped its waypoints by the time a
        // worker gets the chunk.
        int planned_line = -1;
        if (job.window) {
          job.window->SurfaceAt(r.master_position, &planned_line, &r.u_mm,
                                &r.v_mm);
        } else {
          PlannedSurfacePosition(job.track, r.master_position, &planned_line,
                                 &r.u_mm, &r.v_mm);
        }
        result.merged_increments +=
            static_cast<std::uint64_t>(r.merged_increments);
        if (r.flags & kRecordMissedTrigger) ++result.missed_triggers;
        if (r.flags & kRecordPrfLimited) ++result.prf_limited;
        ++chunk->count;
        if (chunk->count == options.chunk_records) {
          pipe.PushFilled(chunk);
          chunk = nullptr;
        }
      }
      t = t_next;
      if (sink_failed || pipe.failed()) {
        stop_all(t);
        break;
      }
      const ControllerStatus sm = d.master->Status(t);
      const ControllerStatus ss = d.slave->Status(t);
      if (sm.state == ControllerState::kFaulted ||
          ss.state == ControllerState::kFaulted) {
        const ControllerStatus& f =
            sm.state == ControllerState::kFaulted ? sm : ss;
        stop_all(t);
        std::ostringstream msg;
        msg << f.fault << " at t = " << f.fault_time_s << " s";
        result.error = msg.str();
        break;
      }
      if (Final(sm.state) && Final(ss.state)) {
        result.completed = sm.state == ControllerState::kFinished &&
                           ss.state == ControllerState::kFinished;
        if (!result.completed) result.error = "a controller was stopped";
        break;
      }
      if (t > options.max_cell_time_s) {
        stop_all(t);
        result.error = "the scan exceeded max_cell_time_s";
        break;
      }
      d.master->ReleaseBefore(t);
      d.slave->ReleaseBefore(t);
    }
  } catch (...) {
    loop_error = std::current_exception();
    stop_all(t);
  }
  if (chunk != nullptr) {
    if (chunk->count > 0) {
      pipe.PushFilled(chunk);
    } else {
      pipe.Release(chunk);
    }
  }
  pipe.Close();
  const double loop_cpu_s = ThreadCpuS() - loop_cpu_start_s;
  for (std::thread& worker : pool) worker.join();
  consumer.join();
  if (loop_error) std::rethrow_exception(loop_error);
  if (const std::exception_ptr e = pipe.device_error())
    std::rethrow_exception(e);
  if (pipe.failed()) {
    result.completed = false;
    result.error = pipe.error();
  }
  result.records_delivered = consumed;
  result.saturated = saturated;
  result.no_signal = no_signal;
  result.cell_time_s = t;
  result.chunk_buffers = pipe.buffers();
  result.wall_s = SteadyS() - wall_start_s;
  result.loop_cpu_s = loop_cpu_s;
  for (std::size_t w = 0; w < workers; ++w) {
    result.worker_cpu_s += worker_cpu_s[w];
    result.worker_wait_s += worker_wait_s[w];
  }
  result.sink_cpu_s = sink_cpu_s;
  result.loop_wait_s = pipe.loop_wait_s();
  result.sink_wait_s = pipe.sink_wait_s();
  return result;
}

}  // namespace utcell::hw
