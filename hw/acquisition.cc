#include "hw/acquisition.h"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <ctime>
#include <deque>
#include <exception>
#include <memory>
#include <mutex>
#include <sstream>
#include <thread>
#include <vector>

#include "engine/geometry/errors.h"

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
  std::vector<Record> records;
  std::vector<std::int16_t> samples;
  std::size_t count = 0;
};

// Bounded hand-over of chunk buffers between the loop and the sink thread. At
// most `max_buffers` exist: one being filled, one being consumed, the rest
// queued; the loop waits for a free one (back-pressure).
class ChunkPipe {
 public:
  ChunkPipe(std::size_t max_buffers, std::size_t records, std::size_t samples)
      : max_buffers_(max_buffers), records_(records), samples_(samples) {}

  Chunk* AcquireFree() {
    std::unique_lock lock(mutex_);
    auto ready = [&] {
      return failed_ || !free_.empty() || all_.size() < max_buffers_;
    };
    if (!ready()) {
      const double t0 = SteadyS();
      cv_.wait(lock, ready);
      producer_wait_s_ += SteadyS() - t0;
    }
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
    return c;
  }
  void PushFull(Chunk* c) {
    {
      std::lock_guard lock(mutex_);
      full_.push_back(c);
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
  Chunk* PopFull() {
    std::unique_lock lock(mutex_);
    auto ready = [&] { return closed_ || !full_.empty(); };
    if (!ready()) {
      const double t0 = SteadyS();
      cv_.wait(lock, ready);
      consumer_wait_s_ += SteadyS() - t0;
    }
    if (full_.empty()) return nullptr;
    Chunk* c = full_.front();
    full_.pop_front();
    return c;
  }
  void Release(Chunk* c) {
    {
      std::lock_guard lock(mutex_);
      free_.push_back(c);
    }
    cv_.notify_all();
  }
  void Fail(std::string message) {
    {
      std::lock_guard lock(mutex_);
      if (!failed_) error_ = std::move(message);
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
  std::size_t buffers() {
    std::lock_guard lock(mutex_);
    return all_.size();
  }
  double producer_wait_s() {
    std::lock_guard lock(mutex_);
    return producer_wait_s_;
  }
  double consumer_wait_s() {
    std::lock_guard lock(mutex_);
    return consumer_wait_s_;
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  std::size_t max_buffers_, records_, samples_;
  std::vector<std::unique_ptr<Chunk>> all_;
  std::vector<Chunk*> free_;
  std::deque<Chunk*> full_;
  bool closed_ = false;
  bool failed_ = false;
  std::string error_;
  double producer_wait_s_ = 0.0;
  double consumer_wait_s_ = 0.0;
};

bool Final(ControllerState s) {
  return s == ControllerState::kFinished || s == ControllerState::kStopped ||
         s == ControllerState::kFaulted;
}

}  // namespace

void PlannedSurfacePosition(const PlannedMotion& motion,
                            const ProgramPosition& pos, int* line, double* u_mm,
                            double* v_mm) {
  const auto& pts = motion.points;
  const int i = std::clamp(pos.segment, 0, static_cast<int>(pts.size()) - 1);
  const int j = std::min(i + 1, static_cast<int>(pts.size()) - 1);
  const double f = pos.fraction;
  *line = f < 1.0 ? pts[i].line : pts[j].line;
  *u_mm = pts[i].u_mm + f * (pts[j].u_mm - pts[i].u_mm);
  *v_mm = pts[i].v_mm + f * (pts[j].v_mm - pts[i].v_mm);
}

AcquisitionResult RunAcquisition(const CellDevices& d, const ScanJob& job,
                                 Clock& clock, RecordSink& sink,
                                 const AcquisitionOptions& options) {
  if (!d.master || !d.slave || !d.board || !d.pulser || !d.digitizer)
    throw InvalidArgument("devices", "every device of the cell is needed");
  if (!job.motion || !job.programs)
    throw InvalidArgument("job", "the job needs its motion and programs");
  if (options.chunk_records < 1)
    throw InvalidArgument("chunk_records", "chunk_records must be >= 1");
  if (options.queue_chunks < 1)
    throw InvalidArgument("queue_chunks", "queue_chunks must be >= 1");
  if (!(options.slice_s > 0.0 && options.slice_s <= 10.0))
    throw InvalidArgument("slice_s", "slice_s must lie in (0, 10] s");

  d.board->Configure(job.board);
  d.pulser->Configure(job.pulser);
  d.digitizer->Configure(job.digitizer);
  const auto n = static_cast<std::size_t>(d.digitizer->record_samples());
  d.master->Load(job.programs->master);
  d.slave->Load(job.programs->slave);

  AcquisitionResult result;
  result.samples_per_record = static_cast<int>(n);
  ChunkPipe pipe(options.queue_chunks + 2, options.chunk_records, n);
  std::uint64_t consumed = 0;  // written by the consumer, read after join
  double sink_cpu_s = 0.0;     // likewise
  const double wall_start_s = SteadyS();
  const double loop_cpu_start_s = ThreadCpuS();
  std::thread consumer([&] {
    const double cpu0 = ThreadCpuS();
    while (Chunk* c = pipe.PopFull()) {
      if (!pipe.failed()) {
        try {
          sink.Consume(
              std::span<const Record>(c->records.data(), c->count),
              std::span<const std::int16_t>(c->samples.data(), c->count * n));
          consumed += c->count;
        } catch (const std::exception& e) {
          pipe.Fail(std::string("record sink: ") + e.what());
        } catch (...) {
          pipe.Fail("record sink: unknown error");
        }
      }
      pipe.Release(c);
    }
    sink_cpu_s = ThreadCpuS() - cpu0;
  });

  // The common start: board armed and both controllers started at t = 0.
  const double t_start = 0.0;
  d.board->Arm(t_start);
  d.master->Start(t_start);
  d.slave->Start(t_start);
  bool pacing = options.start_record == 0;
  double pace_origin = clock.NowS();

  std::vector<TriggerEvent> events;
  Chunk* chunk = nullptr;
  std::uint64_t delivered = 0;
  double t = t_start;
  auto stop_all = [&](double at) {
    d.master->Stop(at);
    d.slave->Stop(at);
  };
  bool sink_failed = false;
  // A device or model exception must not leave the consumer thread running:
  // it is caught here, the controllers stopped and the consumer joined, then
  // rethrown.
  std::exception_ptr loop_error;
  try {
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
        Record& r = chunk->records[chunk->count];
        r = Record{};
        r.index = e.sequence;
        r.time_s = e.time_s;
        r.master_position = e.master_position;
        int planned_line = -1;
        PlannedSurfacePosition(*job.motion, e.master_position, &planned_line,
                               &r.u_mm, &r.v_mm);
        r.line = e.line;
        r.q_master = e.q_master;
        r.q_slave = e.q_slave;
        r.positioner_rad = e.positioner_rad;
        r.X_W_TM = MasterToolPose(*job.motion, e.q_master, e.positioner_rad);
        r.X_W_TS = SlaveToolPose(*job.motion, e.q_slave, e.positioner_rad);
        r.merged_increments = e.merged_increments;
        if (e.merged_increments > 0) {
          r.flags |= kRecordMergedIncrements;
          result.merged_increments +=
              static_cast<std::uint64_t>(e.merged_increments);
        }
        const std::span<std::int16_t> samples(
            chunk->samples.data() + chunk->count * n, n);
        if (!e.pulse_delivered) {
          r.flags |= kRecordMissedTrigger;
          ++result.missed_triggers;
        } else if (!fired) {
          r.flags |= kRecordPrfLimited;
          ++result.prf_limited;
        }
        if (r.has_ascan()) {
          const AcquisitionInfo info = d.digitizer->Acquire(e, samples);
          r.saturated_samples = info.saturated_samples;
          r.min_count = info.min_count;
          r.max_count = info.max_count;
          if (info.saturated) {
            r.flags |= kRecordSaturated;
            ++result.saturated;
          }
          if (!info.signal) {
            r.flags |= kRecordNoSignal;
            ++result.no_signal;
          }
        } else {
          std::fill(samples.begin(), samples.end(), std::int16_t{0});
        }
        ++chunk->count;
        ++delivered;
        if (chunk->count == options.chunk_records) {
          pipe.PushFull(chunk);
          chunk = nullptr;
        }
      }
      t = t_next;
      if (sink_failed) {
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
    }
  } catch (...) {
    loop_error = std::current_exception();
    stop_all(t);
  }
  if (chunk != nullptr) {
    if (chunk->count > 0) {
      pipe.PushFull(chunk);
    } else {
      pipe.Release(chunk);
    }
  }
  pipe.Close();
  const double loop_cpu_s = ThreadCpuS() - loop_cpu_start_s;
  consumer.join();
  if (loop_error) std::rethrow_exception(loop_error);
  if (pipe.failed()) {
    result.completed = false;
    result.error = pipe.error();
  }
  (void)delivered;
  result.records_delivered = consumed;
  result.cell_time_s = t;
  result.chunk_buffers = pipe.buffers();
  result.wall_s = SteadyS() - wall_start_s;
  result.loop_cpu_s = loop_cpu_s;
  result.sink_cpu_s = sink_cpu_s;
  result.loop_wait_s = pipe.producer_wait_s();
  result.sink_wait_s = pipe.consumer_wait_s();
  return result;
}

}  // namespace utcell::hw
