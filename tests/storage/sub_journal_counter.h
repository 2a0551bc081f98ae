#pragma once

// A VFS for tests that forwards everything to SQLite's default VFS and counts
// the statement and savepoint journals ("sub-journals") that SQLite spills
// to a temporary file: SQLite opens those through the VFS only when one
// outgrows its in-memory threshold (storage/database.cc).

#include <sqlite3.h>

#include <atomic>
#include <cstdlib>

#include "storage/database.h"

namespace utcell::storage::testing {

/// Installed as the default VFS for its lifetime: connections opened while it
/// lives go through it (close them before it goes). One at a time.
class SubJournalCounter {
 public:
  SubJournalCounter() {
    // SQLite takes its process-wide settings only before it initialises,
    // which sqlite3_vfs_find does: a Database first, as the server would.
    { Database first(":memory:"); }
    real_ = sqlite3_vfs_find(nullptr);
    if (real_ == nullptr) std::abort();
    vfs_ = *real_;
    vfs_.zName = "utcell-sub-journal-counter";
    vfs_.xOpen = &Open;
    count_ = 0;
    if (sqlite3_vfs_register(&vfs_, /*makeDflt=*/1) != SQLITE_OK) std::abort();
  }
  ~SubJournalCounter() { sqlite3_vfs_unregister(&vfs_); }
  SubJournalCounter(const SubJournalCounter&) = delete;
  SubJournalCounter& operator=(const SubJournalCounter&) = delete;

  /// Sub-journal files opened since construction.
  int files() const { return count_.load(); }

 private:
  static int Open(sqlite3_vfs*, sqlite3_filename name, sqlite3_file* file,
                  int flags, int* out_flags) {
    if ((flags & SQLITE_OPEN_SUBJOURNAL) != 0) ++count_;
    return real_->xOpen(real_, name, file, flags, out_flags);
  }

  static inline sqlite3_vfs* real_ = nullptr;
  static inline std::atomic<int> count_{0};
  sqlite3_vfs vfs_{};
};

}  // namespace utcell::storage::testing
