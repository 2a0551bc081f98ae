#include "storage/quota.h"

#include <algorithm>
#include <string>

#include "storage/scan_file.h"

namespace utcell::storage {
namespace {

// SQLite's default max_page_count is 1073741823 (4294967294 since 3.45); a
// connection at or above the smaller one has no quota of ours (the server
// caps --max-db-bytes at 1 TiB, 2^28 pages of 4 KiB).
constexpr std::int64_t kSqliteMaxPageCount = 1073741823;

}  // namespace

void ApplyQuota(Database& db, std::uint64_t max_db_bytes) {
  if (max_db_bytes == 0) return;
  const auto page =
      static_cast<std::uint64_t>(db.QueryInt64("PRAGMA page_size"));
  const std::uint64_t scan_files = ScanFiles(db.filename()).TotalBytes();
  const std::uint64_t left =
      max_db_bytes > scan_files ? max_db_bytes - scan_files : 0;
  // Round up: page_size × count ≥ the bytes left.
  const std::uint64_t pages =
      std::max<std::uint64_t>(1, (left + page - 1) / page);
  db.QueryInt64("PRAGMA max_page_count = " + std::to_string(pages));
}

std::optional<std::uint64_t> QuotaFreeBytes(Database& db) {
  const std::int64_t max_pages = db.QueryInt64("PRAGMA max_page_count");
  if (max_pages >= kSqliteMaxPageCount) return std::nullopt;
  const std::int64_t used = db.QueryInt64("PRAGMA page_count") -
                            db.QueryInt64("PRAGMA freelist_count");
  const std::int64_t page = db.QueryInt64("PRAGMA page_size");
  return max_pages > used ? static_cast<std::uint64_t>(max_pages - used) *
                                static_cast<std::uint64_t>(page)
                          : 0;
}

}  // namespace utcell::storage
