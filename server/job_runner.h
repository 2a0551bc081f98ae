#pragma once

#include <atomic>
#include <condition_variable>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "api/job_events.h"
#include "api/metrics.h"
#include "server/database_provider.h"
#include "server/jobs/pipeline.h"

namespace utcell::server {

/// The worker side of the job queue. The jobs table is the queue: workers claim
/// the oldest queued job (an atomic UPDATE … RETURNING), run its mode's
/// pipeline on their own connection, and record the outcome. Progress and state
/// go to the database and to JobEvents. Stop() asks running pipelines to stop
/// at their next chunk boundary; resumable jobs are then left `queued` with
/// their checkpoint, others fail with reason "interrupted".
class JobRunner {
 public:
  JobRunner(DatabaseProvider& databases, api::JobEvents& events,
            api::Metrics& metrics, int workers);
  ~JobRunner();

  /// Adds a mode. Before Start().
  void Register(const std::string& mode,
                std::unique_ptr<jobs::Pipeline> pipeline, bool resumable);
  bool Resumable(const std::string& mode) const;

  /// Start-up recovery: no job stays in a running state after a crash (see
  /// JobRepository::RecoverInterrupted). Returns a one-line summary for the
  /// log.
  std::string Recover();
  void Start();
  /// Wakes idle workers (a job was queued or a cancel requested).
  void Wake();
  /// Stops the workers; running jobs stop at their next checkpoint. Idempotent.
  void Stop();

 private:
  struct Mode {
    std::unique_ptr<jobs::Pipeline> pipeline;
    bool resumable = false;
  };
  void WorkerLoop();
  void RunOne(storage::Database& db, const storage::JobRecord& job);
  void Publish(const storage::JobRecord& job);
  void UpdateGauges(storage::Database& db);

  DatabaseProvider& databases_;
  api::JobEvents& events_;
  api::Metrics& metrics_;
  int worker_count_;
  std::map<std::string, Mode> modes_;
  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  uint64_t wake_count_ = 0;
  std::atomic<bool> stopping_{false};
};

}  // namespace utcell::server
