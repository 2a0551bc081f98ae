#pragma once

#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "storage/database.h"

namespace utcell::server {

/// One SQLite connection per thread and per provider: SQLite connections are
/// not shared between threads (storage/database.h), and WAL lets them read
/// while one writes. The schema is migrated once, by the first connection,
/// before any other opens.
class DatabaseProvider {
 public:
  /// Opens the first connection and migrates the schema; throws storage::Error.
  explicit DatabaseProvider(std::string path);
  ~DatabaseProvider();

  /// This thread's connection, opened on first use.
  storage::Database& ThisThread();
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  uint64_t id_;
  std::mutex mutex_;
  std::vector<std::shared_ptr<storage::Database>>
      all_;  // closed with the provider
};

}  // namespace utcell::server
