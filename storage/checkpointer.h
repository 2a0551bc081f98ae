#pragma once

// Moves WAL checkpoints off a writer's thread. In WAL mode each commit appends
// to the -wal file and a checkpoint copies those pages into the database file
// and syncs it; SQLite runs the checkpoint inside the commit that crosses
// wal_autocheckpoint pages, so a bulk writer (a scan storing A-scans at
// 100 k/s) stops for every sync. While a BackgroundCheckpointer lives, the
// writer's connection does not checkpoint (wal_autocheckpoint = 0) and a
// thread with its own connection runs passive checkpoints, which never block
// the writer or readers; the disk writes of both then overlap. On destruction
// the thread stops and the writer's interval is restored to SQLite's default.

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
  /// A passive checkpoint every `interval`. A writer that never pauses keeps
  /// the WAL from restarting (SQLite restarts it only when every frame is
  /// copied at the start of a write), so once the WAL holds `restart_frames`
  /// and a passive checkpoint has copied them all, a RESTART checkpoint
  /// (which waits for the writer's current commit, then makes the next one
  /// start the WAL over) bounds it; the default of 16384 frames is 64 MB of
  /// 4 kB pages.
  explicit BackgroundCheckpointer(
      Database& writer,
      std::chrono::milliseconds interval = std::chrono::milliseconds(50),
      int restart_frames = 16384);
  ~BackgroundCheckpointer();
  BackgroundCheckpointer(const BackgroundCheckpointer&) = delete;
  BackgroundCheckpointer& operator=(const BackgroundCheckpointer&) = delete;

  /// Checkpoints run so far (passive and restart), restarts among them, and
  /// the most WAL frames one found.
  std::int64_t checkpoints() const;
  std::int64_t restarts() const;
  std::int64_t max_wal_frames() const;
  /// The last error of the thread ("" if none); a failed checkpoint is
  /// retried at the next interval (SQLite checkpoints again at the next
  /// commit after the destructor restores the interval in any case).
  std::string last_error() const;

 private:
  void Loop(Database db);

  Database& writer_;
  std::chrono::milliseconds interval_;
  int restart_frames_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  bool stop_ = false;
  std::int64_t checkpoints_ = 0;
  std::int64_t restarts_ = 0;
  std::int64_t max_wal_frames_ = 0;
  std::string error_;
  std::thread thread_;
};

}  // namespace utcell::storage
