#include "server/database_provider.h"

#include <algorithm>
#include <atomic>
#include <map>

#include "storage/migrations.h"
#include "storage/scan_file.h"

namespace utcell::server {

namespace {
std::atomic<uint64_t> next_provider_id{1};
// Per thread: provider id → that thread's connection. Weak, so a connection
// closed by its provider's destructor is not used again by a thread that
// outlives it.
thread_local std::map<uint64_t, std::weak_ptr<storage::Database>> connections;

}  // namespace

DatabaseProvider::DatabaseProvider(std::string path, Options options)
    : path_(std::move(path)), options_(options), id_(next_provider_id++) {
  auto first =
      std::make_shared<storage::Database>(storage::OpenAndMigrate(path_));
  Configure(*first);
  all_.push_back(first);
  connections[id_] = first;
}

DatabaseProvider::~DatabaseProvider() {
  std::lock_guard lock(mutex_);
  all_.clear();
}

void DatabaseProvider::Configure(storage::Database& db) const {
  ApplyQuota(db, options_.max_db_bytes);
}

void DatabaseProvider::RefreshQuota(storage::Database& db) const {
  ApplyQuota(db, options_.max_db_bytes);
}

storage::Database& DatabaseProvider::ThisThread() {
  auto& weak = connections[id_];
  if (auto db = weak.lock()) return *db;
  auto db = std::make_shared<storage::Database>(path_);
  Configure(*db);
  {
    std::lock_guard lock(mutex_);
    all_.push_back(db);
  }
  weak = db;
  return *db;
}

}  // namespace utcell::server
