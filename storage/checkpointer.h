#pragma once

// Moves most of the WAL checkpointing off a writer's thread. In WAL mode each
// commit appends to the -wal file and a checkpoint copies those pages into the
// database file and syncs it; SQLite runs the checkpoint inside the commit
// that crosses wal_autocheckpoint pages (1000 by default), so a bulk writer (a
// scan storing A-scans at 100 k/s) stops for a sync every few milliseconds.
// While a BackgroundCheckpointer lives, a thread with its own connection runs
// passive checkpoints, which never block the writer or readers, and the
// writer's own interval is raised to `restart_bytes`: when the WAL reaches
// it, the writer's commit copies only what the passive checkpoints have not,
// and the next commit starts the WAL over. The WAL stays bounded even under
// a writer faster than the disk; most of the copying overlaps the writing.
// On destruction the thread stops and SQLite's default interval is restored.

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>

#include "storage/database.h"

namespace utcell::storage {

class BackgroundCheckpointer {
 public:
  /// `writer` must outlive this object and be a file database in WAL mode
  /// (for an in-memory one this does nothing). Throws Error when the second
  /// connection cannot be opened or the pragma fails.
  /// A passive checkpoint every `interval`; the writer checkpoints itself
  /// once the WAL holds `restart_bytes` of pages (64 MiB; whole pages, at
  /// least one).
  explicit BackgroundCheckpointer(
      Database& writer,
      std::chrono::milliseconds interval = std::chrono::milliseconds(50),
      std::int64_t restart_bytes = std::int64_t{64} << 20);
  ~BackgroundCheckpointer();
  BackgroundCheckpointer(const BackgroundCheckpointer&) = delete;
  BackgroundCheckpointer& operator=(const BackgroundCheckpointer&) = delete;

  /// Passive checkpoints run so far, and the most WAL frames one found.
  std::int64_t checkpoints() const;
  std::int64_t max_wal_frames() const;
  /// The last error of the thread ("" if none); a failed checkpoint is
  /// retried at the next interval.
  std::string last_error() const;

 private:
  void Loop(Database db);

  Database& writer_;
  std::chrono::milliseconds interval_;
  std::int64_t restart_frames_ = 0;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::int64_t checkpoints_ = 0;
  std::int64_t max_wal_frames_ = 0;
  std::string error_;
  std::thread thread_;
};

/// One passive checkpoint of `db`'s file on a thread of its own connection,
/// started at construction: the WAL's committed pages are copied into the
/// database file and both are synced while the caller goes on. Wait() (or
/// the destructor) joins it. A checkpoint that fails or finds readers in the
/// way leaves the pages in the WAL, where SQLite's own checkpoints take them
/// later: nothing is lost, and the outcome is only reported. Does nothing
/// for an in-memory database. Never throws but std::system_error when the
/// thread cannot start.
class CheckpointOnThread {
 public:
  explicit CheckpointOnThread(const Database& db);
  ~CheckpointOnThread();
  CheckpointOnThread(const CheckpointOnThread&) = delete;
  CheckpointOnThread& operator=(const CheckpointOnThread&) = delete;

  /// Joins the thread (once; later calls give the same answer). True when
  /// the checkpoint copied every frame of the WAL; false when it did not (or
  /// for an in-memory database).
  bool Wait();

 private:
  std::thread thread_;
  bool complete_ = false;
};

}  // namespace utcell::storage
