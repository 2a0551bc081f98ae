#pragma once

// The upper computer's acquisition loop (seed 000 §2.1): downloads the two
// programs (or streams them: ScanJob::window), starts motion and acquisition
// together, and on every board trigger fires the pulser and records the
// A-scan with the position data. Records stream to a RecordSink in chunks
// through a bounded queue (the sink runs on its own thread and may be slow:
// the loop then waits); with streamed programs the whole run's memory is
// bounded however long the scan. Everything is computed on the cell timeline,
// so the records are the same for any clock and any sink speed.

#include <Eigen/Geometry>
#include <atomic>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "hw/clock.h"
#include "hw/devices.h"

namespace utcell::hw {

/// Record flags (bits of Record::flags).
enum RecordFlag : std::uint32_t {
  kRecordMissedTrigger = 1u << 0,     ///< pulse lost: no A-scan (samples 0)
  kRecordMergedIncrements = 1u << 1,  ///< increments merged (board rate)
  kRecordPrfLimited = 1u << 2,        ///< pulser refused (PRF): samples 0
  kRecordSaturated = 1u << 3,         ///< some samples at a rail
  kRecordNoSignal = 1u << 4,          ///< no transmitted beam: noise only
};

/// One position-tagged acquisition. Poses are what the encoders say (FK of
/// the joints and the positioner angle at the board's time stamp), in W.
struct Record {
  std::uint64_t index = 0;  ///< trigger number from the scan start, 0-based
  double time_s = 0.0;      ///< board time stamp since the common start
  int line = -1;
  double u_mm = 0.0;  ///< planned (u, v) at the master's program position
  double v_mm = 0.0;
  ProgramPosition master_position;
  Eigen::Isometry3d X_WTM = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WTS = Eigen::Isometry3d::Identity();
  Joints q_master = Joints::Zero();
  Joints q_slave = Joints::Zero();
  double positioner_rad = 0.0;  ///< positioner encoder at time_s (rad)
  std::uint32_t flags = 0;
  int merged_increments = 0;
  int saturated_samples = 0;
  std::int16_t min_count = 0;
  std::int16_t max_count = 0;
  bool has_ascan() const {
    return (flags & (kRecordMissedTrigger | kRecordPrfLimited)) == 0;
  }
};

/// What a sink computes for one chunk in Prepare and uses in Consume (e.g.
/// the chunk encoded for storage). Owned by the chunk buffer and reused.
class PreparedChunk {
 public:
  virtual ~PreparedChunk() = default;
};

/// Receives the records: `samples` holds records.size() × samples_per_record
/// int16 values, record i at [i·n, (i+1)·n). Consume is called from the
/// loop's sink thread, one call at a time, records in index order. An
/// exception from either call ends the acquisition (failed, with its
/// message), after the chunks before it were consumed.
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// Work on one chunk that needs nothing but the chunk, run on the loop's
  /// worker threads, several chunks at once and in any order, before Consume
  /// gets the same chunk: the place for CPU work such as encoding, which
  /// then spreads over the cores. `prepared` belongs to the chunk buffer
  /// (null the first time; keep its allocations for the next chunk). The
  /// default does nothing.
  virtual void Prepare(std::span<const Record> /*records*/,
                       std::span<const std::int16_t> /*samples*/,
                       std::unique_ptr<PreparedChunk>& /*prepared*/) const {}
  /// Consume with what Prepare left for this chunk (may be null). The
  /// default forwards to Consume.
  virtual void ConsumePrepared(std::span<const Record> records,
                               std::span<const std::int16_t> samples,
                               PreparedChunk* /*prepared*/) {
    Consume(records, samples);
  }
  virtual void Consume(std::span<const Record> records,
                       std::span<const std::int16_t> samples) = 0;
  /// Called on the sink's thread (the one that consumes) when no chunk has
  /// come for AcquisitionOptions::sink_idle_s of wall time: a slow scan fills
  /// a chunk only every few seconds, and a sink that looks for a stop or a
  /// cancel between chunks (setting AcquisitionOptions::cancel) would
  /// otherwise look that seldom. An exception fails the scan as one from
  /// Consume does. The default does nothing.
  virtual void Idle() {}
};

/// The devices of one cell (not owned).
struct CellDevices {
  RobotController* master = nullptr;
  RobotController* slave = nullptr;
  PositionBoard* board = nullptr;
  Pulser* pulser = nullptr;
  Digitizer* digitizer = nullptr;
};

/// What the upper computer needs about the job (not owned).
struct ScanJob {
  /// The kinematics: models, bases, tools, the positioner (its points are
  /// not read: the programs and the track hold what the scan needs).
  const PlannedMotion* motion = nullptr;
  /// Whole programs: RunAcquisition loads them into the controllers.
  const ProgramPair* programs = nullptr;  ///< from BuildPrograms
  /// Per program waypoint the planned (u, v, line) (SurfaceTrack).
  std::span<const SurfaceWaypoint> track;
  /// Or streamed programs: RunAcquisition loads the window into both
  /// controllers (RobotController::Load(window, arm)); it also gives the
  /// planned (u, v, line), and `programs` and `track` are not read. The loop
  /// tells the controllers what it has passed (ReleaseBefore) after every
  /// slice. A window is run once: build a new one to run again.
  std::shared_ptr<ProgramWindow> window;
  BoardSettings board;
  PulserSettings pulser;
  DigitizerSettings digitizer;
  /// The digitizer was set up with `motion`'s kinematics (models, bases,
  /// tools, positioner): each trigger then carries the tool poses the
  /// acquisition computed for its record (TriggerEvent::X_WTM, X_WTS).
  bool digitizer_shares_motion = false;
};

struct AcquisitionOptions {
  std::size_t chunk_records = 1024;  ///< records per Consume call, ≥ 1
  std::size_t queue_chunks = 4;      ///< chunks waiting for the sink, ≥ 1
  /// Resume: records before this index are not acquired (no A-scan is
  /// computed, nothing is delivered); later ones are identical to a full run.
  std::uint64_t start_record = 0;
  double slice_s = 0.05;  ///< cell time per board poll / clock pacing step
  /// Set (from any thread) to cancel; checked every slice. The records of
  /// the chunk being filled are delivered.
  const std::atomic<bool>* cancel = nullptr;
  /// > 0: the chunk being filled is handed to the sink, however few records
  /// it holds, once it has been filling for this much wall time (checked
  /// after each slice), so that a slow, paced scan's records reach the sink
  /// this often. 0: chunks are handed on full (or at the end) only. Records
  /// are the same either way; only their chunking differs.
  double flush_after_s = 0.0;
  /// Wall time without a chunk after which the sink's Idle() runs, > 0.
  double sink_idle_s = 0.1;
  /// Safety limit on the cell time (s); the run fails beyond it.
  double max_cell_time_s = 1e6;
  /// Threads that turn triggers into records (tool poses, A-scans, the
  /// sink's Prepare), a chunk each: 0 = one per core (at most 8); 1 with a
  /// digitizer that is not concurrent_acquire(). Records are the same for
  /// any count.
  std::size_t workers = 0;
};

struct AcquisitionResult {
  bool completed = false;  ///< the scan ran to its end
  bool cancelled = false;
  std::string error;                    ///< why it did not complete
  std::uint64_t triggers = 0;           ///< records of the whole scan so far
  std::uint64_t records_delivered = 0;  ///< passed to the sink
  std::uint64_t missed_triggers = 0;
  std::uint64_t merged_increments = 0;
  std::uint64_t prf_limited = 0;
  std::uint64_t saturated = 0;
  std::uint64_t no_signal = 0;
  double cell_time_s = 0.0;  ///< cell time at the end
  int samples_per_record = 0;
  /// Chunk buffers ever allocated (≤ queue_chunks + workers + 2: the memory
  /// bound).
  std::size_t chunk_buffers = 0;
  std::size_t workers = 0;  ///< worker threads used
  /// Where the time went: wall time of the run; CPU time of the loop thread
  /// (board, triggers), of the workers together (poses, A-scans, Prepare) and
  /// of the sink thread (Consume: storage); and how long each waited.
  double wall_s = 0.0;
  double loop_cpu_s = 0.0;
  double worker_cpu_s = 0.0;
  double sink_cpu_s = 0.0;
  double loop_wait_s = 0.0;    ///< loop blocked: every chunk buffer in use
  double worker_wait_s = 0.0;  ///< workers idle, summed: loop-bound
  double sink_wait_s = 0.0;    ///< sink idle, waiting for the next chunk
};

/// The worker threads RunAcquisition uses: `options.workers`, or one per
/// core (at most 8); 1 for a digitizer that is not concurrent_acquire().
std::size_t AcquisitionWorkers(const AcquisitionOptions& options,
                               bool concurrent_acquire);
/// The most chunk buffers it allocates (AcquisitionResult::chunk_buffers):
/// the queue, one per worker, the one the loop fills and the one the sink
/// consumes.
std::size_t MaxChunkBuffers(const AcquisitionOptions& options,
                            std::size_t workers);

/// Runs one scan on `devices`: configures the board, pulser and digitizer
/// from `job`, loads both programs, arms the board and starts both
/// controllers at the same instant, then polls the board slice by slice
/// (pacing with `clock`), turning every trigger into a Record and an A-scan.
/// Three stages with bounded hand-over: the loop thread (board, pulser) fills
/// chunks, the workers complete them (poses, A-scans, sink.Prepare), the
/// sink thread consumes them in order.
/// Ends when both controllers have finished (completed), a controller faults
/// (failed: the records up to the fault are delivered), the sink throws, or
/// `cancel` is set (both controllers are stopped). Throws
/// utcell::InvalidArgument for invalid options or job settings (before any
/// motion), and what the devices' Configure/Load throw.
AcquisitionResult RunAcquisition(const CellDevices& devices, const ScanJob& job,
                                 Clock& clock, RecordSink& sink,
                                 const AcquisitionOptions& options = {});

/// Planned (line, u, v) at a program position (linear between points of a
/// non-empty track).
void PlannedSurfacePosition(std::span<const SurfaceWaypoint> track,
                            const ProgramPosition& pos, int* line, double* u_mm,
                            double* v_mm);

}  // namespace utcell::hw
