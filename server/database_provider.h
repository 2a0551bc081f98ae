#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "storage/database.h"

namespace utcell::server {

/// Limits applied to every connection of a DatabaseProvider.
struct DatabaseProviderOptions {
  /// Quota on the database file in bytes (0 = none). Every connection gets
  /// PRAGMA max_page_count = ceil(max_db_bytes / page_size), so a write
  /// that would grow the file past it fails with SQLITE_FULL
  /// (storage::ErrorKind::kFull) and rolls back; free pages (deleted rows)
  /// are reused first. The WAL file is not counted. A file already larger
  /// than the quota is opened, but only writes that free or reuse pages
  /// succeed until it is below the quota again. The scan files
  /// (storage/scan_file.h) count against it too: a scan is refused when
  /// file and scan files leave too little (QuotaFreeBytes), and a scan file
  /// is capped at what they leave when its job starts.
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

/// Bytes the database may still grow by under its connection's
/// max_page_count (free pages inside the file count as space), less what its
/// scan files hold (storage/scan_file.h: the quota covers them too), or
/// nullopt when the connection has no quota (SQLite's default maximum). For
/// the submission-time check beside the file system's free space, and for
/// the cap of a scan file. Throws storage::Error.
std::optional<std::uint64_t> QuotaFreeBytes(storage::Database& db);

}  // namespace utcell::server
