#include "server/job_runner.h"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <thread>
#include <utility>
#include <vector>

#include "api/job_json.h"
#include "api/nde_routes.h"
#include "api/problem.h"
#include "storage/database.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"

namespace utcell::server {

using storage::JobState;

JobRunner::JobRunner(DatabaseProvider& databases, api::JobEvents& events,
                     api::Metrics& metrics, int workers)
    : databases_(databases),
      events_(events),
      metrics_(metrics),
      worker_count_(workers) {}

JobRunner::~JobRunner() { Stop(); }

void JobRunner::Register(const std::string& mode,
                         std::unique_ptr<jobs::Pipeline> pipeline,
                         bool resumable) {
  modes_[mode] = Mode{std::move(pipeline), resumable};
}

bool JobRunner::Resumable(const std::string& mode) const {
  auto it = modes_.find(mode);
  return it != modes_.end() && it->second.resumable;
}

std::string JobRunner::Recover() {
  storage::Database& db = databases_.ThisThread();
  storage::JobRepository jobs(db);
  auto report = jobs.RecoverInterrupted(
      [this](std::string_view mode) { return Resumable(std::string(mode)); });
  std::string summary =
      "recovered interrupted jobs: " + std::to_string(report.requeued.size()) +
      " resumed, " + std::to_string(report.failed.size()) + " failed, " +
      std::to_string(report.cancelled.size()) + " cancelled";
  // A job deleted just before a crash can leave its scan file behind (the
  // row goes first, the file after): nothing refers to it any more.
  const storage::ScanFiles files(db.filename());
  int orphans = 0;
  for (const std::string& id : files.JobIds()) {
    if (jobs.Get(id)) continue;
    try {
      files.Remove(id);
      ++orphans;
    } catch (const std::filesystem::filesystem_error& e) {
      std::cerr << "utcell: cannot remove the orphaned scan file of job " << id
                << ": " << e.what() << "\n";
    }
  }
  if (orphans > 0)
    summary += "; removed " + std::to_string(orphans) +
               " scan file(s) of deleted jobs";
  if (const int n = api::RemoveStaleNdeExports(db.filename()); n > 0)
    summary +=
        "; removed " + std::to_string(n) + " temporary NDE export file(s)";
  std::vector<std::pair<std::string, std::string>> unreadable;
  if (const int n = files.RollBackInterrupted(&unreadable); n > 0)
    summary += "; rolled back the last transaction of " + std::to_string(n) +
               " scan file(s)";
  for (const auto& [id, error] : unreadable)
    std::cerr << "utcell: the scan file of job " << id
              << " could not be opened to roll back its last transaction: "
              << error << "\n";
  return summary;
}

void JobRunner::Start() {
  for (int i = 0; i < worker_count_; ++i) {
    workers_.emplace_back([this] { WorkerLoop(); });
  }
}

void JobRunner::Wake() {
  {
    std::lock_guard lock(mutex_);
    ++wake_count_;
  }
  wake_.notify_all();
}

void JobRunner::Stop() {
  {
    // Under the lock: a worker that has just found nothing to wake for, and
    // not yet blocked, would otherwise miss the notification and sleep out
    // its timeout.
    std::lock_guard lock(mutex_);
    if (stopping_.exchange(true)) return;
  }
  wake_.notify_all();
  for (auto& t : workers_) {
    if (t.joinable()) t.join();
  }
}

void JobRunner::Publish(const storage::JobRecord& job) {
  events_.Publish(job.id, api::JobJson(job));
}

void JobRunner::UpdateGauges(storage::Database& db) {
  storage::JobRepository jobs(db);
  auto counts = jobs.CountByState();
  double running = static_cast<double>(counts[JobState::kPlanning] +
                                       counts[JobState::kScanning] +
                                       counts[JobState::kImaging]);
  metrics_.SetQueueDepth(static_cast<double>(counts[JobState::kQueued]),
                         running);
}

void JobRunner::WorkerLoop() {
  storage::Database& db = databases_.ThisThread();
  storage::JobRepository jobs(db);
  while (!stopping_) {
    // The wake count before looking: a job queued (and Wake called) while
    // ClaimNext looks must end the wait below at once.
    uint64_t seen = 0;
    {
      std::lock_guard lock(mutex_);
      seen = wake_count_;
    }
    std::optional<storage::JobRecord> job;
    try {
      job = jobs.ClaimNext();
      UpdateGauges(db);
    } catch (const std::exception& e) {
      std::cerr << "job queue: cannot claim a job: " << e.what() << "\n";
    }
    if (job && stopping_) {
      // Claimed as the server began to stop: back to the queue for the next
      // start rather than run and interrupted at once (a plan job, which
      // cannot resume, would fail). If that fails, RecoverInterrupted deals
      // with it at the next start.
      try {
        jobs.SetState(job->id, JobState::kQueued);
      } catch (const std::exception& e) {
        std::cerr << "job " << job->id << ": cannot requeue: " << e.what()
                  << "\n";
      }
      break;
    }
    if (job) {
      RunOne(db, *job);
      continue;
    }
    // Nothing queued: sleep until woken, with a periodic look in case a job was
    // queued by another process sharing the database.
    std::unique_lock lock(mutex_);
    wake_.wait_for(lock, std::chrono::seconds(1),
                   [&] { return stopping_ || wake_count_ != seen; });
  }
}

namespace {

// The problem of a job that a storage error failed, in the stage it was in
// (scanning, for a chunk that did not fit), with what it had stored: every
// committed chunk stays, the failed one rolled back.
nlohmann::json StorageFailure(storage::Database& db, const std::string& id,
                              JobState state, const storage::Error& e) {
  nlohmann::json extra = {{"reason", e.is_full()   ? "database_full"
                                     : e.is_busy() ? "database_locked"
                                                   : "storage_error"}};
  std::string stored;
  try {
    storage::ScanSource source(db, id);
    if (auto info = storage::ScanRepository(source.db()).Info(id)) {
      extra["records_stored"] = info->records_stored;
      stored = "; " + std::to_string(info->records_stored) +
               " records were stored and are kept";
    }
  } catch (const std::exception&) {
  }
  const std::string detail =
      e.is_full()   ? "the database is full (the --max-db-bytes quota or the "
                      "disk): "
      : e.is_busy() ? "the database stayed locked by another connection: "
                    : "storage error: ";
  return api::JobProblem(std::string(storage::ToString(state)),
                         detail + e.message() + stored, std::move(extra));
}

}  // namespace

void JobRunner::RunOne(storage::Database& db,
                       const storage::JobRecord& claimed) {
  storage::JobRepository jobs(db);
  storage::JobRecord job = claimed;
  Publish(job);
  auto finish = [&](JobState state, std::optional<nlohmann::json> error) {
    std::optional<std::string> error_text;
    if (error) error_text = error->dump();
    // Each attempt waits up to the busy timeout for another connection's
    // lock; a lock held longer must not leave the job "scanning" until the
    // next start, so a busy database is retried until the server stops (the
    // job is then recovered at the next start). Other errors are not retried.
    for (int attempt = 1;; ++attempt) {
      try {
        jobs.SetState(job.id, state, error_text);
        if (auto fresh = jobs.Get(job.id)) job = *fresh;
        if (attempt > 1) {
          std::cerr << "job " << job.id << ": end recorded after " << attempt
                    << " attempts (database was locked)\n";
        }
        break;
      } catch (const storage::Error& e) {
        if (e.is_busy() && !stopping_) {
          if (attempt == 1) {
            std::cerr << "job " << job.id << ": database locked, retrying "
                      << "the end of the job: " << e.what() << "\n";
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(200));
          continue;
        }
        std::cerr << "job " << job.id << ": cannot record its end: " << e.what()
                  << "\n";
        break;
      } catch (const std::exception& e) {
        std::cerr << "job " << job.id << ": cannot record its end: " << e.what()
                  << "\n";
        break;
      }
    }
    Publish(job);
    metrics_.JobFinished(job.mode, std::string(storage::ToString(job.state)));
  };
  const auto problem = [](const std::string& stage, std::string detail,
                          nlohmann::json extra) {
    return api::JobProblem(stage, std::move(detail), std::move(extra));
  };

  auto mode = modes_.find(job.mode);
  if (mode == modes_.end()) {
    finish(
        JobState::kFailed,
        problem("queue",
                "no pipeline for mode '" + job.mode + "' in this server", {}));
    return;
  }
  nlohmann::json request =
      nlohmann::json::parse(job.request_json, nullptr, false);
  if (request.is_discarded()) {
    finish(JobState::kFailed,
           problem("queue", "stored request is not JSON", {}));
    return;
  }
  jobs::JobContext context(
      job, std::move(request), db, [this] { return stopping_.load(); },
      [this](const storage::JobRecord& r) { Publish(r); });
  context.set_live_publisher(
      [this, id = job.id](auto live) { events_.SetLive(id, std::move(live)); });
  try {
    // The job's writes are capped at what the quota leaves now.
    databases_.RefreshQuota(db);
    mode->second.pipeline->Run(context);
    finish(JobState::kCompleted, std::nullopt);
  } catch (const jobs::Stopped&) {
    bool user_cancel = false;
    try {
      user_cancel = jobs.IsCancelRequested(job.id);
    } catch (const std::exception&) {
    }
    if (user_cancel || !stopping_) {
      finish(JobState::kCancelled, std::nullopt);
    } else if (mode->second.resumable) {
      // Server shutdown: leave it for the next start (RecoverInterrupted
      // requeues it).
      job = context.job();
      Publish(job);
    } else {
      finish(JobState::kFailed,
             problem("queue", "interrupted: the server stopped during the job",
                     {{"reason", "interrupted"}}));
    }
  } catch (const jobs::StageError& e) {
    finish(JobState::kFailed, problem(e.stage(), e.what(), e.extra()));
  } catch (const storage::Error& e) {
    finish(JobState::kFailed,
           StorageFailure(db, job.id, context.job().state, e));
  } catch (const std::exception& e) {
    std::string stage(storage::ToString(context.job().state));
    finish(JobState::kFailed, problem(stage, e.what(), {}));
  }
}

}  // namespace utcell::server
