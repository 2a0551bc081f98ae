#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "storage/database.h"
#include "storage/quota.h"

namespace utcell::server {

/// Limits applied to every connection of a DatabaseProvider.
struct DatabaseProviderOptions {
  /// Quota on the database file and its scan files (storage/scan_file.h)
  /// together, in bytes (0 = none). Every connection gets a
  /// PRAGMA max_page_count (ApplyQuota) of what the quota leaves the file
  /// once the scan files are counted, so a write that would grow the file
  /// past it fails with SQLITE_FULL (storage::ErrorKind::kFull) and rolls
  /// back; free pages (deleted rows) are reused first. The WAL file is not
  /// counted. A file already larger than its share is opened, but only writes
  /// that free or reuse pages succeed until it is below it again.
  std::uint64_t max_db_bytes = 0;
};

/// One SQLite connection per thread and per provider: SQLite connections are
/// not shared between threads (storage/database.h), and WAL lets them read
/// while one writes. The schema is migrated once, by the first connection,
/// before any other opens.
class DatabaseProvider {
 public:
  using Options = DatabaseProviderOptions;

  /// Opens the first connection and migrates the schema; throws storage::Error.
  explicit DatabaseProvider(std::string path, Options options = {});
  ~DatabaseProvider();

  /// This thread's connection, opened on first use (with the quota applied).
  /// Throws storage::Error.
  storage::Database& ThisThread();
  /// ApplyQuota(db, options().max_db_bytes): before a job, as the scan files
  /// may have grown or gone since the connection opened.
  void RefreshQuota(storage::Database& db) const;
  const std::string& path() const { return path_; }
  const Options& options() const { return options_; }

 private:
  void Configure(storage::Database& db) const;

  std::string path_;
  Options options_;
  uint64_t id_;
  std::mutex mutex_;
  std::vector<std::shared_ptr<storage::Database>>
      all_;  // closed with the provider
};

}  // namespace utcell::server
