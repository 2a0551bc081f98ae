#include "storage/checkpointer.h"

#include <sqlite3.h>

#include <algorithm>
#include <climits>
#include <string>
#include <utility>

namespace utcell::storage {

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
  std::unique_lock lock(mutex_);
  while (!cv_.wait_for(lock, interval_, [&] { return stop_; })) {
    lock.unlock();
    int wal_frames = 0;
    int copied = 0;
    const int rc = sqlite3_wal_checkpoint_v2(
        db.handle(), nullptr, SQLITE_CHECKPOINT_PASSIVE, &wal_frames, &copied);
    lock.lock();
    if (rc == SQLITE_OK) {
      ++checkpoints_;
      max_wal_frames_ = std::max<std::int64_t>(max_wal_frames_, wal_frames);
    } else if (rc != SQLITE_BUSY) {
      error_ = sqlite3_errmsg(db.handle());
    }
  }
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
