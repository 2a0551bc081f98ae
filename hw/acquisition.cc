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
#include <optional>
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
    TriggerEvent event = EventOf(r);
    if (job.digitizer_shares_motion) {
      event.X_WTM = &r.X_WTM;
      event.X_WTS = &r.X_WTS;
    }
    try {
      info = digitizer.Acquire(event, samples);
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

namespace {

// Throws InvalidArgument naming what is missing or out of range.
void CheckAcquisitionInputs(const CellDevices& d, const ScanJob& job,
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
}

// Configures the devices for the job and loads both programs; returns the
// samples of a record.
std::size_t ConfigureDevices(const CellDevices& d, const ScanJob& job) {
  d.board->Configure(job.board);
  d.pulser->Configure(job.pulser);
  d.digitizer->Configure(job.digitizer);
  if (job.window) {
    d.master->Load(job.window, ProgramArm::kMaster);
    d.slave->Load(job.window, ProgramArm::kSlave);
  } else {
    d.master->Load(job.programs->master);
    d.slave->Load(job.programs->slave);
  }
  return static_cast<std::size_t>(d.digitizer->record_samples());
}

// What the sink thread counted, read after it has been joined.
struct SinkTotals {
  std::uint64_t consumed = 0, saturated = 0, no_signal = 0;
  double cpu_s = 0.0;
};

// The sink thread: the completed chunks in order into the sink, which is
// told when none came for `idle_s`; what it throws fails the scan, in chunk
// order.
void DrainChunks(ChunkPipe& pipe, RecordSink& sink, std::size_t n,
                 double idle_s, SinkTotals* totals) {
  const double cpu0 = ThreadCpuS();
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
    Chunk* c = pipe.PopNextDone(idle_s, &idle);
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
          totals->consumed += c->count;
          totals->saturated += c->saturated;
          totals->no_signal += c->no_signal;
        });
      }
      if (c->device_error) pipe.Fail("device error", c->device_error);
    }
    pipe.Release(c);
  }
  totals->cpu_s = ThreadCpuS() - cpu0;
}

// The worker threads: each completes the filled chunks it takes (poses and
// A-scans, the sink's Prepare) and hands them on. Join after closing the
// pipe; a constructor that cannot start them all closes it and joins those
// it started.
class Workers {
 public:
  Workers(std::size_t count, ChunkPipe& pipe, const ScanJob& job,
          Digitizer& digitizer, RecordSink& sink, std::size_t n)
      : cpu_s_(count, 0.0), wait_s_(count, 0.0) {
    try {
      pool_.reserve(count);
      for (std::size_t w = 0; w < count; ++w) {
        pool_.emplace_back([&, w, n] {
          const double cpu0 = ThreadCpuS();
          while (Chunk* c = pipe.PopFilled(&wait_s_[w])) {
            CompleteChunk(job, digitizer, sink, n, *c);
            pipe.PushDone(c);
          }
          cpu_s_[w] = ThreadCpuS() - cpu0;
        });
      }
    } catch (...) {
      // No thread may be left joinable (~thread would call
      // std::terminate): the ones started see the pipe closed and end.
      pipe.Close();
      Join();
      throw;
    }
  }
  void Join() {
    for (std::thread& worker : pool_) worker.join();
    pool_.clear();
  }
  double cpu_s() const { return Sum(cpu_s_); }
  double wait_s() const { return Sum(wait_s_); }

 private:
  static double Sum(const std::vector<double>& v) {
    double s = 0.0;
    for (double x : v) s += x;
    return s;
  }
  std::vector<double> cpu_s_, wait_s_;
  std::vector<std::thread> pool_;
};

// The loop thread's state between slices of cell time.
struct Loop {
  const CellDevices& d;
  const ScanJob& job;
  const AcquisitionOptions& options;
  ChunkPipe& pipe;
  Clock& clock;
  AcquisitionResult& result;
  Chunk* chunk = nullptr;      // being filled
  double chunk_begun_s = 0.0;  // wall time its first record was taken
  double t = 0.0;              // cell time
  bool pacing = false;  // the clock paces the loop (past the resume point)
  double pace_origin = 0.0;

  void StopAll(double at) const {
    d.master->Stop(at);
    d.slave->Stop(at);
  }

  // Takes trigger `e` into the chunk being filled; false when no chunk
  // buffer can be had (the sink failed).
  bool Take(const TriggerEvent& e, double t_next) {
    ++result.triggers;
    const bool fired = e.pulse_delivered && d.pulser->Fire(e.time_s);
    if (e.sequence < options.start_record) return true;
    if (!pacing) {
      pacing = true;
      pace_origin = clock.NowS() - t_next;
    }
    if (chunk == nullptr) {
      chunk = pipe.AcquireFree();
      if (chunk == nullptr) return false;
      chunk_begun_s = SteadyS();
    }
    Record& r = chunk->records[chunk->count] = RecordOf(e, fired);
    // The planned (u, v) here, where the master's position is fresh: a
    // streamed program has dropped its waypoints by the time a worker gets
    // the chunk.
    int planned_line = -1;
    if (job.window) {
      job.window->SurfaceAt(r.master_position, &planned_line, &r.u_mm, &r.v_mm);
    } else {
      PlannedSurfacePosition(job.track, r.master_position, &planned_line,
                             &r.u_mm, &r.v_mm);
    }
    result.merged_increments += static_cast<std::uint64_t>(r.merged_increments);
    if (r.flags & kRecordMissedTrigger) ++result.missed_triggers;
    if (r.flags & kRecordPrfLimited) ++result.prf_limited;
    ++chunk->count;
    if (chunk->count == options.chunk_records) {
      pipe.PushFilled(chunk);
      chunk = nullptr;
    }
    return true;
  }

  // After a slice: whether the scan has ended (a fault, both controllers
  // done, past the cell-time limit), with result.completed / error set.
  bool Ended() {
    const ControllerStatus sm = d.master->Status(t);
    const ControllerStatus ss = d.slave->Status(t);
    if (sm.state == ControllerState::kFaulted ||
        ss.state == ControllerState::kFaulted) {
      const ControllerStatus& f =
          sm.state == ControllerState::kFaulted ? sm : ss;
      StopAll(t);
      std::ostringstream msg;
      msg << f.fault << " at t = " << f.fault_time_s << " s";
      result.error = msg.str();
      return true;
    }
    if (Final(sm.state) && Final(ss.state)) {
      result.completed = sm.state == ControllerState::kFinished &&
                         ss.state == ControllerState::kFinished;
      if (!result.completed) result.error = "a controller was stopped";
      return true;
    }
    if (t > options.max_cell_time_s) {
      StopAll(t);
      result.error = "the scan exceeded max_cell_time_s";
      return true;
    }
    return false;
  }

  // Arms the board, starts both controllers at t = 0 (the common start) and
  // runs slice after slice until the scan ends, is cancelled or the sink
  // fails.
  void Run() {
    std::vector<TriggerEvent> events;
    d.board->Arm(0.0);
    d.master->Start(0.0);
    d.slave->Start(0.0);
    pace_origin = clock.NowS();
    for (;;) {
      if (options.cancel && options.cancel->load()) {
        StopAll(t);
        result.cancelled = true;
        result.error = "cancelled";
        return;
      }
      const double t_next = t + options.slice_s;
      if (pacing) clock.SleepUntilS(pace_origin + t_next);
      events.clear();
      d.board->Poll(t_next, &events);
      bool sink_failed = false;
      for (const TriggerEvent& e : events) {
        if (!Take(e, t_next)) {
          sink_failed = true;
          break;
        }
      }
      t = t_next;
      if (sink_failed || pipe.failed()) {
        StopAll(t);
        return;
      }
      if (Ended()) return;
      if (options.flush_after_s > 0 && chunk != nullptr && chunk->count > 0 &&
          SteadyS() - chunk_begun_s >= options.flush_after_s)
        FlushChunk();
      d.master->ReleaseBefore(t);
      d.slave->ReleaseBefore(t);
    }
  }

  // Hands the chunk being filled on (or back, when empty).
  void FlushChunk() {
    if (chunk == nullptr) return;
    if (chunk->count > 0) {
      pipe.PushFilled(chunk);
    } else {
      pipe.Release(chunk);
    }
    chunk = nullptr;
  }
};

}  // namespace

AcquisitionResult RunAcquisition(const CellDevices& d, const ScanJob& job,
                                 Clock& clock, RecordSink& sink,
                                 const AcquisitionOptions& options) {
  CheckAcquisitionInputs(d, job, options);
  const std::size_t n = ConfigureDevices(d, job);
  AcquisitionResult result;
  result.samples_per_record = static_cast<int>(n);
  const std::size_t workers =
      AcquisitionWorkers(options, d.digitizer->concurrent_acquire());
  result.workers = workers;
  ChunkPipe pipe(MaxChunkBuffers(options, workers), options.chunk_records, n);
  const double wall_start_s = SteadyS();
  const double loop_cpu_start_s = ThreadCpuS();
  SinkTotals totals;
  std::thread consumer(
      [&] { DrainChunks(pipe, sink, n, options.sink_idle_s, &totals); });
  std::optional<Workers> pool;
  try {
    pool.emplace(workers, pipe, job, *d.digitizer, sink, n);
  } catch (...) {
    // The pool has closed the pipe and joined what it started; the sink
    // thread sees the pipe closed and ends.
    consumer.join();
    throw;
  }

  Loop loop{.d = d,
            .job = job,
            .options = options,
            .pipe = pipe,
            .clock = clock,
            .result = result,
            .pacing = options.start_record == 0};
  // A device or model exception must not leave the other threads running:
  // it is caught here, the controllers stopped and the threads joined, then
  // rethrown. Arming and starting are inside: a device that fails to (a
  // real driver can) must end the threads like any other device error, and
  // stop a controller that did start.
  std::exception_ptr loop_error;
  try {
    loop.Run();
  } catch (...) {
    loop_error = std::current_exception();
    loop.StopAll(loop.t);
  }
  loop.FlushChunk();
  pipe.Close();
  const double loop_cpu_s = ThreadCpuS() - loop_cpu_start_s;
  pool->Join();
  consumer.join();
  if (loop_error) std::rethrow_exception(loop_error);
  if (const std::exception_ptr e = pipe.device_error())
    std::rethrow_exception(e);
  if (pipe.failed()) {
    result.completed = false;
    result.error = pipe.error();
  }
  result.records_delivered = totals.consumed;
  result.saturated = totals.saturated;
  result.no_signal = totals.no_signal;
  result.cell_time_s = loop.t;
  result.chunk_buffers = pipe.buffers();
  result.wall_s = SteadyS() - wall_start_s;
  result.loop_cpu_s = loop_cpu_s;
  result.worker_cpu_s = pool->cpu_s();
  result.worker_wait_s = pool->wait_s();
  result.sink_cpu_s = totals.cpu_s;
  result.loop_wait_s = pipe.loop_wait_s();
  result.sink_wait_s = pipe.sink_wait_s();
  return result;
}

}  // namespace utcell::hw
