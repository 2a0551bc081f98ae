#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>

#include "api/job_events.h"
#include "api/metrics.h"
#include "api/validate.h"

namespace utcell::storage {
class Database;
}

namespace utcell::api {

/// Limits checked before any work starts. Defaults are sized for this class of
/// machine (2 cores, 24 GiB): the paper's largest scan (349 k A-scans of 1000
/// samples, ~0.7 GB) fits with room to spare.
struct Limits {
  size_t max_body_bytes = 64u << 20;         ///< request body (mesh uploads)
  size_t max_trajectory_points = 2'000'000;  ///< postprocess / CAM import
  size_t max_scan_points = 5'000'000;        ///< raster points of one job
  uint64_t max_ascan_bytes = 16ull << 30;    ///< A-scan samples of one job
  size_t max_queued_jobs = 64;  ///< beyond this POST /jobs answers 503
  /// --max-db-bytes: the database file and its scan files (0: no quota).
  uint64_t max_db_bytes = 0;
  /// --max-job-memory-bytes: a job's estimated peak memory (0: no limit; the
  /// server's default is half the machine's memory).
  uint64_t max_job_memory_bytes = 0;
};

struct ApiContext;

/// What POST /jobs learnt of a valid request of a mode: the spec to store,
/// the estimate it answers with and the part the job uses.
struct JobAdmission {
  /// The canonical spec (api/job_spec.h: every default filled in), which the
  /// job stores and GET /api/v1/jobs/{id} shows as "request"; null: the
  /// request is stored as it was sent.
  nlohmann::json spec;
  /// {"points", "ascan_bytes", "cell_time_s", ...}
  nlohmann::json estimate = nlohmann::json::object();
  std::string part_id;  ///< empty: the job uses no part
};

/// A job mode the server can run ("plan", "through_transmission", ...): how
/// POST /jobs decodes and validates its request and estimates its size.
/// `admit` records field errors in the Validator (its admission is then not
/// used) and throws ApiError (422 with the estimate, 404, 507) when the job
/// cannot run.
struct JobMode {
  bool resumable = false;
  std::function<JobAdmission(Validator& v, const nlohmann::json& request,
                             const ApiContext& context)>
      admit;
};

/// What handlers need from the server, passed in by reference: no globals.
struct ApiContext {
  Limits limits;
  Metrics* metrics = nullptr;
  /// This thread's database connection (SQLite connections are not shared by
  /// threads).
  std::function<storage::Database&()> database;
  JobEvents* events = nullptr;
  /// Wakes the job workers after a job was queued or a cancel was requested.
  std::function<void()> wake_workers;
  std::map<std::string, JobMode> job_modes;
  std::chrono::milliseconds sse_heartbeat{15000};
  /// Jobs of mode "diagnostic" exercise the queue (steps, checkpoints, cancel)
  /// without the cell; only accepted when the server runs with --diagnostics.
  bool diagnostics = false;
};

}  // namespace utcell::api
