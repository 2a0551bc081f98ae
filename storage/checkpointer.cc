#include "storage/checkpointer.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <string>
#include <utility>

namespace utcell::storage {
namespace {

// One passive checkpoint of `db`'s file: the WAL's frames (`wal_frames`) and
// those backfilled into the database file since its last restart (`copied`).
struct PassiveResult {
  int rc = SQLITE_OK;
  int wal_frames = 0;
  int copied = 0;
};

PassiveResult PassiveCheckpoint(Database& db) {
  PassiveResult r;
  r.rc =
      sqlite3_wal_checkpoint_v2(db.handle(), nullptr, SQLITE_CHECKPOINT_PASSIVE,
                                &r.wal_frames, &r.copied);
  return r;
}

}  // namespace

BackgroundCheckpointer::BackgroundCheckpointer(
    Database& writer, std::chrono::milliseconds interval,
    std::int64_t restart_bytes)
    : writer_(writer), interval_(interval) {
  if (writer_.is_memory()) return;
  const std::int64_t page = writer_.QueryInt64("PRAGMA page_size");
  restart_frames_ = std::clamp<std::int64_t>(restart_bytes / page, 1, INT_MAX);
  Database own(writer_.filename());
  writer_.Execute("PRAGMA wal_autocheckpoint = " +
                  std::to_string(restart_frames_));
  thread_ = std::thread(&BackgroundCheckpointer::Loop, this, std::move(own));
}

BackgroundCheckpointer::~BackgroundCheckpointer() {
  if (!thread_.joinable()) return;
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
  try {
    writer_.Execute("PRAGMA wal_autocheckpoint = 1000");
  } catch (...) {
    // A connection that cannot run a pragma fails its next statement anyway.
  }
}

void BackgroundCheckpointer::Loop(Database db) {
  // The database file, to flush what the passive checkpoints copied into it.
  // A passive checkpoint under a writer that keeps appending never catches up
  // with the WAL's end, so SQLite never syncs the database file on it; the
  // writer's own checkpoint at restart_bytes then syncs every page copied
  // since the last restart (64 MiB: a stall of about 0.1 s on the CI disk,
  // which stops the whole acquisition). fdatasync here, on a descriptor of
  // our own (the sync is per file, not per descriptor), writes those pages
  // out off the writer's thread; the writer's sync finds little left to do.
  // It only adds durability: SQLite's own syncs are unchanged.
  const int db_fd = ::open(writer_.filename().c_str(), O_RDONLY | O_CLOEXEC);
  int last_copied = 0;
  std::unique_lock lock(mutex_);
  while (!cv_.wait_for(lock, interval_, [&] { return stop_; })) {
    lock.unlock();
    const auto [rc, wal_frames, copied] = PassiveCheckpoint(db);
    // `copied` counts the WAL's frames backfilled since its last restart:
    // sync when this checkpoint added to them (or the WAL restarted).
    if (rc == SQLITE_OK && copied != last_copied && copied > 0 && db_fd >= 0)
      ::fdatasync(db_fd);
    if (rc == SQLITE_OK) last_copied = copied;
    lock.lock();
    if (rc == SQLITE_OK) {
      ++checkpoints_;
      max_wal_frames_ = std::max<std::int64_t>(max_wal_frames_, wal_frames);
    } else if (rc != SQLITE_BUSY) {
      error_ = sqlite3_errmsg(db.handle());
    }
  }
  if (db_fd >= 0) ::close(db_fd);
}

CheckpointOnThread::CheckpointOnThread(const Database& db) {
  if (db.is_memory()) return;
  thread_ = std::thread([this, path = db.filename()] {
    try {
      Database own(path);
      const PassiveResult r = PassiveCheckpoint(own);
      complete_ = r.rc == SQLITE_OK && r.copied == r.wal_frames;
    } catch (...) {
      complete_ = false;  // the pages stay in the WAL
    }
  });
}

CheckpointOnThread::~CheckpointOnThread() { Wait(); }

bool CheckpointOnThread::Wait() {
  if (thread_.joinable()) thread_.join();
  return complete_;
}

std::int64_t BackgroundCheckpointer::checkpoints() const {
  std::lock_guard lock(mutex_);
  return checkpoints_;
}

std::int64_t BackgroundCheckpointer::max_wal_frames() const {
  std::lock_guard lock(mutex_);
  return max_wal_frames_;
}

std::string BackgroundCheckpointer::last_error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

}  // namespace utcell::storage
