#include "storage/job_repository.h"

#include <sqlite3.h>

#include <array>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <utility>

#include "storage/ids.h"
#include "storage/page.h"

namespace utcell::storage {
namespace {

constexpr std::array<std::string_view, 7> kStateNames = {
    "queued",    "planning", "scanning", "imaging",
    "completed", "failed",   "cancelled"};

constexpr std::string_view kColumns =
    "seq, id, mode, state, request_json, part_id, points_done, points_total, "
    "progress_fraction, error_json, checkpoint_json, cancel_requested, "
    "created_at, started_at, finished_at";

constexpr int kIdAttempts = 4;

std::string Sql(std::string_view head, std::string_view tail = {}) {
  std::string sql(head);
  sql += kColumns;
  sql += tail;
  return sql;
}

JobRecord ReadJob(const Statement& s) {
  JobRecord r;
  r.seq = s.ColumnInt64(0);
  r.id = s.ColumnText(1);
  r.mode = s.ColumnText(2);
  std::optional<JobState> state = ParseJobState(s.ColumnTextView(3));
  // The CHECK constraint on jobs.state makes anything else impossible.
  r.state = state.value_or(JobState::kFailed);
  r.request_json = s.ColumnText(4);
  r.part_id = s.ColumnOptionalText(5);
  r.points_done = s.ColumnInt64(6);
  r.points_total = s.ColumnInt64(7);
  r.progress_fraction = s.ColumnDouble(8);
  r.error_json = s.ColumnOptionalText(9);
  r.checkpoint_json = s.ColumnOptionalText(10);
  r.cancel_requested = s.ColumnInt64(11) != 0;
  r.created_at = s.ColumnText(12);
  r.started_at = s.ColumnOptionalText(13);
  r.finished_at = s.ColumnOptionalText(14);
  return r;
}

// The SQL list of non-terminal states, for WHERE clauses (constants, not
// input).
constexpr std::string_view kRunningStates =
    "('planning', 'scanning', 'imaging')";
constexpr std::string_view kActiveStates =
    "('queued', 'planning', 'scanning', 'imaging')";

}  // namespace

std::string_view ToString(JobState state) {
  return kStateNames[static_cast<std::size_t>(state)];
}

std::optional<JobState> ParseJobState(std::string_view text) {
  for (std::size_t i = 0; i < kStateNames.size(); ++i) {
    if (kStateNames[i] == text) return static_cast<JobState>(i);
  }
  return std::nullopt;
}

bool IsTerminal(JobState state) {
  return state == JobState::kCompleted || state == JobState::kFailed ||
         state == JobState::kCancelled;
}

JobRepository::JobRepository(Database& db, Clock clock)
    : db_(db), clock_(std::move(clock)) {}

JobRecord JobRepository::Insert(const NewJob& job) {
  const std::string now = FormatTimestamp(clock_());
  for (int attempt = 0;; ++attempt) {
    const std::string id = job.id.value_or(NewId());
    auto s = db_.Cached(
        Sql("INSERT INTO jobs (id, mode, state, request_json, part_id, "
            "points_total, created_at) VALUES (:id, :mode, 'queued', :request, "
            ":part, :total, :now) RETURNING "));
    s->BindText(":id", id);
    s->BindText(":mode", job.mode);
    s->BindText(":request", job.request_json);
    s->BindOptionalText(":part", job.part_id);
    s->BindInt64(":total", job.points_total);
    s->BindText(":now", now);
    try {
      s->Step();
      JobRecord record = ReadJob(*s);
      s->Run();
      return record;
    } catch (const Error& e) {
      // Only a generated id may be retried; a 64-bit collision is all but
      // impossible, but a retry is cheaper than a confusing 409.
      if (job.id || attempt + 1 >= kIdAttempts ||
          e.extended_code() != SQLITE_CONSTRAINT_UNIQUE ||
          e.message().find("jobs.id") == std::string::npos) {
        throw;
      }
    }
  }
}

std::optional<JobRecord> JobRepository::Get(std::string_view id) {
  auto s = db_.Cached(Sql("SELECT ", " FROM jobs WHERE id = :id"));
  s->BindText(":id", id);
  if (!s->Step()) return std::nullopt;
  return ReadJob(*s);
}

JobPage JobRepository::List(std::optional<JobState> state, int limit,
                            const std::optional<std::string>& cursor) {
  const Keyset keyset(limit, cursor);
  auto s = db_.Cached(
      state ? Sql("SELECT ",
                  " FROM jobs WHERE state = :state AND seq < :before "
                  "ORDER BY seq DESC LIMIT :limit")
            : Sql("SELECT ",
                  " FROM jobs WHERE seq < :before ORDER BY seq DESC "
                  "LIMIT :limit"));
  if (state) s->BindText(":state", ToString(*state));
  keyset.Bind(*s);
  return keyset.ReadPage(*s, ReadJob);
}

std::map<JobState, std::int64_t> JobRepository::CountByState() {
  std::map<JobState, std::int64_t> counts;
  for (std::size_t i = 0; i < kStateNames.size(); ++i) {
    counts[static_cast<JobState>(i)] = 0;
  }
  auto s = db_.Cached("SELECT state, COUNT(*) FROM jobs GROUP BY state");
  while (s->Step()) {
    if (auto state = ParseJobState(s->ColumnTextView(0))) {
      counts[*state] = s->ColumnInt64(1);
    }
  }
  return counts;
}

std::int64_t JobRepository::CountQueued() {
  auto s = db_.Cached("SELECT COUNT(*) FROM jobs WHERE state = 'queued'");
  s->Step();
  return s->ColumnInt64(0);
}

std::optional<JobRecord> JobRepository::ClaimNext() {
  // One statement: the sub-select and the update run under the same write lock,
  // so two connections can never claim the same row.
  Transaction tx(db_);
  std::optional<JobRecord> claimed;
  {
    auto s = db_.Cached(
        Sql("UPDATE jobs SET state = 'planning', started_at = :now "
            "WHERE seq = (SELECT seq FROM jobs WHERE state = 'queued' "
            "ORDER BY seq LIMIT 1) RETURNING "));
    s->BindText(":now", FormatTimestamp(clock_()));
    if (s->Step()) {
      claimed = ReadJob(*s);
      s->Run();
    }
  }
  tx.Commit();
  return claimed;
}

bool JobRepository::UpdateProgress(std::string_view id,
                                   std::int64_t points_done,
                                   std::int64_t points_total, double fraction) {
  auto s = db_.Cached(
      "UPDATE jobs SET points_done = :done, points_total = :total, "
      "progress_fraction = :fraction WHERE id = :id");
  s->BindInt64(":done", points_done);
  s->BindInt64(":total", points_total);
  s->BindDouble(":fraction", fraction);
  s->BindText(":id", id);
  s->Run();
  return db_.Changes() > 0;
}

bool JobRepository::SetState(std::string_view id, JobState state,
                             const std::optional<std::string>& error_json) {
  std::string sql =
      "UPDATE jobs SET state = :state, error_json = COALESCE(:error, "
      "error_json), finished_at = CASE WHEN :terminal THEN :now ELSE "
      "finished_at END WHERE id = :id AND state IN ";
  sql += kActiveStates;
  auto s = db_.Cached(sql);
  s->BindText(":state", ToString(state));
  s->BindOptionalText(":error", error_json);
  s->BindInt64(":terminal", IsTerminal(state) ? 1 : 0);
  s->BindText(":now", FormatTimestamp(clock_()));
  s->BindText(":id", id);
  s->Run();
  return db_.Changes() > 0;
}

CancelResult JobRepository::RequestCancel(std::string_view id) {
  Transaction tx(db_);
  CancelResult result;
  {
    auto get =
        db_.Cached("SELECT state, cancel_requested FROM jobs WHERE id = :id");
    get->BindText(":id", id);
    if (!get->Step()) return CancelResult::kNotFound;
    const JobState state =
        ParseJobState(get->ColumnTextView(0)).value_or(JobState::kFailed);
    const bool flagged = get->ColumnInt64(1) != 0;
    if (IsTerminal(state)) return CancelResult::kNotCancellable;
    if (flagged) return CancelResult::kAlreadyRequested;
    result = state == JobState::kQueued ? CancelResult::kCancelled
                                        : CancelResult::kRequested;
  }
  {
    auto set = db_.Cached(
        "UPDATE jobs SET cancel_requested = 1, "
        "state = CASE WHEN state = 'queued' THEN 'cancelled' ELSE state END, "
        "finished_at = CASE WHEN state = 'queued' THEN :now ELSE finished_at "
        "END WHERE id = :id");
    set->BindText(":now", FormatTimestamp(clock_()));
    set->BindText(":id", id);
    set->Run();
  }
  tx.Commit();
  return result;
}

bool JobRepository::IsCancelRequested(std::string_view id) {
  auto s = db_.Cached("SELECT cancel_requested FROM jobs WHERE id = :id");
  s->BindText(":id", id);
  return s->Step() && s->ColumnInt64(0) != 0;
}

bool JobRepository::SaveCheckpoint(std::string_view id,
                                   std::string_view checkpoint_json) {
  auto s = db_.Cached(
      "UPDATE jobs SET checkpoint_json = :checkpoint WHERE id = :id");
  s->BindText(":checkpoint", checkpoint_json);
  s->BindText(":id", id);
  s->Run();
  return db_.Changes() > 0;
}

RecoveryReport JobRepository::RecoverInterrupted(
    const std::function<bool(std::string_view mode)>& resumable) {
  Transaction tx(db_);
  struct Interrupted {
    std::string id;
    std::string mode;
    std::string state;
    bool has_checkpoint;
    bool cancel_requested;
  };
  std::vector<Interrupted> jobs;
  {
    std::string sql =
        "SELECT id, mode, state, checkpoint_json IS NOT NULL, "
        "cancel_requested FROM jobs WHERE state IN ";
    sql += kRunningStates;
    sql += " ORDER BY seq";
    auto s = db_.Cached(sql);
    while (s->Step()) {
      jobs.push_back({s->ColumnText(0), s->ColumnText(1), s->ColumnText(2),
                      s->ColumnInt64(3) != 0, s->ColumnInt64(4) != 0});
    }
  }
  const std::string now = FormatTimestamp(clock_());
  RecoveryReport report;
  for (const Interrupted& job : jobs) {
    if (job.cancel_requested) {
      auto s = db_.Cached(
          "UPDATE jobs SET state = 'cancelled', finished_at = :now "
          "WHERE id = :id");
      s->BindText(":now", now);
      s->BindText(":id", job.id);
      s->Run();
      report.cancelled.push_back(job.id);
    } else if (resumable && resumable(job.mode)) {
      // Without a checkpoint nothing was committed yet: a resumable mode's
      // stages are deterministic, so it starts again from the beginning.
      auto s = db_.Cached("UPDATE jobs SET state = 'queued' WHERE id = :id");
      s->BindText(":id", job.id);
      s->Run();
      report.requeued.push_back(job.id);
    } else {
      const nlohmann::json error = {
          {"title", "interrupted"},
          {"detail", "the server stopped while the job was " + job.state +
                         "; jobs of mode '" + job.mode + "' cannot be resumed"},
          {"state", job.state},
      };
      auto s = db_.Cached(
          "UPDATE jobs SET state = 'failed', error_json = :error, "
          "finished_at = :now WHERE id = :id");
      s->BindText(":error", error.dump());
      s->BindText(":now", now);
      s->BindText(":id", job.id);
      s->Run();
      report.failed.push_back(job.id);
    }
  }
  tx.Commit();
  return report;
}

bool JobRepository::Delete(std::string_view id) {
  auto s = db_.Cached("DELETE FROM jobs WHERE id = :id");
  s->BindText(":id", id);
  s->Run();
  return db_.Changes() > 0;
}

}  // namespace utcell::storage
