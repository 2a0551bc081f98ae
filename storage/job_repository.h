#pragma once

// Jobs: the queue of scan / plan work and its progress, state and checkpoints.

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "storage/clock.h"
#include "storage/database.h"
#include "storage/page.h"

namespace utcell::storage {

enum class JobState {
  kQueued,
  kPlanning,
  kScanning,
  kImaging,
  kCompleted,
  kFailed,
  kCancelled,
};

/// "queued", "planning", "scanning", "imaging", "completed", "failed",
/// "cancelled".
std::string_view ToString(JobState state);
/// The state named by `text` (exactly as ToString spells it), else nullopt.
std::optional<JobState> ParseJobState(std::string_view text);
/// completed, failed and cancelled.
bool IsTerminal(JobState state);

/// One row of `jobs`. Timestamps are RFC 3339 UTC with milliseconds.
struct JobRecord {
  std::int64_t seq = 0;  ///< insertion order; newer jobs have larger seq
  std::string id;
  std::string mode;  ///< e.g. "through_transmission", "plan"
  JobState state = JobState::kQueued;
  std::string request_json;
  std::optional<std::string> part_id;  ///< NULL once the part was deleted
  std::int64_t points_done = 0;
  std::int64_t points_total = 0;
  double progress_fraction = 0.0;
  std::optional<std::string> error_json;
  std::optional<std::string> checkpoint_json;
  bool cancel_requested = false;
  std::string created_at;
  std::optional<std::string> started_at;
  std::optional<std::string> finished_at;
};

/// What Insert needs; the job starts `queued`.
struct NewJob {
  std::optional<std::string> id;  ///< nullopt: generate one (NewId())
  std::string mode;
  std::string request_json;
  std::optional<std::string> part_id;
  std::int64_t points_total = 0;
};

/// A page of the newest-first job listing.
using JobPage = Page<JobRecord>;

enum class CancelResult {
  kCancelled,  ///< it was queued: now `cancelled` (no runner holds it)
  kRequested,  ///< it is running: cancel_requested set; the runner stops it
  kAlreadyRequested,  ///< running and already flagged
  kNotCancellable,    ///< already completed, failed or cancelled (HTTP 409)
  kNotFound,
};

/// What RecoverInterrupted did, by job id.
struct RecoveryReport {
  std::vector<std::string> requeued;  ///< back to `queued`, checkpoint kept
  std::vector<std::string> failed;  ///< `failed`, error {"title":"interrupted"}
  std::vector<std::string> cancelled;  ///< had a cancel request: `cancelled`
};

/// Jobs in one Database. Holds a reference to it: same thread rules (not
/// thread-safe; one repository per connection). Every method throws Error on an
/// SQLite failure (kBusy, kFull, kConstraint, ...).
class JobRepository {
 public:
  explicit JobRepository(Database& db, Clock clock = SystemClock());

  /// Inserts a queued job with created_at = now. A generated id that collides
  /// is regenerated. Throws Error kConstraint for a duplicate given id or a
  /// part_id that does not exist.
  JobRecord Insert(const NewJob& job);

  std::optional<JobRecord> Get(std::string_view id);

  /// Newest first. `state` filters; `limit` in 1..1000; `cursor` is a previous
  /// page's next_cursor. Throws std::invalid_argument for a bad limit or a
  /// cursor that DecodeCursor rejects (HTTP 400).
  JobPage List(std::optional<JobState> state, int limit,
               const std::optional<std::string>& cursor = std::nullopt);

  /// Number of jobs in each state; every state is present (0 when none).
  std::map<JobState, std::int64_t> CountByState();
  std::int64_t CountQueued();

  /// Atomically takes the oldest queued job (FIFO by seq), moves it to
  /// `planning` with started_at = now, and returns it; nullopt when none is
  /// queued. Safe against other connections claiming at the same time: each job
  /// goes to one.
  std::optional<JobRecord> ClaimNext();

  /// Sets progress. Returns false if there is no such job.
  bool UpdateProgress(std::string_view id, std::int64_t points_done,
                      std::int64_t points_total, double fraction);

  /// Moves a non-terminal job to `state`; a terminal `state` sets finished_at =
  /// now. `error_json`, when given, replaces error_json (otherwise it is kept).
  /// Returns false if the job does not exist or is already terminal (a finished
  /// job never changes state again, so a late runner cannot overwrite
  /// `cancelled`).
  bool SetState(std::string_view id, JobState state,
                const std::optional<std::string>& error_json = std::nullopt);

  /// See CancelResult. One transaction.
  CancelResult RequestCancel(std::string_view id);

  /// False also when the job does not exist.
  bool IsCancelRequested(std::string_view id);

  /// Stores the resume point. Call it inside the caller's Transaction that
  /// writes the chunk it describes, so both commit or neither. Returns false if
  /// no job.
  bool SaveCheckpoint(std::string_view id, std::string_view checkpoint_json);

  /// At start-up, before any runner: every job left in
  /// planning/scanning/imaging becomes `cancelled` if a cancel was requested,
  /// else `queued` if `resumable(mode)` is true (it resumes from its
  /// checkpoint, or starts again when it had none), else
  /// `failed` with error_json
  /// {"title":"interrupted","detail":...,"state":<state it was in>}. One
  /// transaction.
  RecoveryReport RecoverInterrupted(
      const std::function<bool(std::string_view mode)>& resumable);

  /// Deletes the job and (ON DELETE CASCADE) its artifacts, whatever its state;
  /// the caller decides whether a running job may be deleted. Returns false if
  /// no such job.
  bool Delete(std::string_view id);

 private:
  Database& db_;
  Clock clock_;
};

}  // namespace utcell::storage
