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

// SQLite's default max_page_count is 1073741823 (4294967294 since 3.45); a
// connection at or above the smaller one has no quota of ours (Config caps
// --max-db-bytes at 1 TiB, 2^28 pages of 4 KiB).
constexpr std::int64_t kSqliteMaxPageCount = 1073741823;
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

void ApplyQuota(storage::Database& db, std::uint64_t max_db_bytes) {
  if (max_db_bytes == 0) return;
  const auto page =
      static_cast<std::uint64_t>(db.QueryInt64("PRAGMA page_size"));
  const std::uint64_t scan_files =
      storage::ScanFiles(db.filename()).TotalBytes();
  const std::uint64_t left =
      max_db_bytes > scan_files ? max_db_bytes - scan_files : 0;
  // Round up: page_size × count ≥ the bytes left.
  const std::uint64_t pages =
      std::max<std::uint64_t>(1, (left + page - 1) / page);
  db.QueryInt64("PRAGMA max_page_count = " + std::to_string(pages));
}

std::optional<std::uint64_t> QuotaFreeBytes(storage::Database& db) {
  const std::int64_t max_pages = db.QueryInt64("PRAGMA max_page_count");
  if (max_pages >= kSqliteMaxPageCount) return std::nullopt;
  const std::int64_t used = db.QueryInt64("PRAGMA page_count") -
                            db.QueryInt64("PRAGMA freelist_count");
  const std::int64_t page = db.QueryInt64("PRAGMA page_size");
  return max_pages > used ? static_cast<std::uint64_t>(max_pages - used) *
                                static_cast<std::uint64_t>(page)
                          : 0;
}

}  // namespace utcell::server
