#include "storage/scan_schema.h"

#include <string>

namespace utcell::storage {
namespace {

// The text is cut around the one clause that differs, so that the rest exists
// once. Records and samples of a chunk live in two tables so that position
// queries read the small records blob without the samples' overflow pages.
// The CHECK on compression lists every SampleCompression
// (storage/scan_repository.h).
constexpr std::string_view kBeforeJobReference = R"sql(
CREATE TABLE scans (
  job_id TEXT PRIMARY KEY)sql";

constexpr std::string_view kJobReference =
    " REFERENCES jobs(id) ON DELETE CASCADE";

constexpr std::string_view kAfterJobReference = R"sql(,
  settings_json TEXT NOT NULL,
  samples_per_record INTEGER NOT NULL CHECK (samples_per_record > 0),
  record_layout INTEGER NOT NULL,
  compression TEXT NOT NULL CHECK (compression IN ('none', 'zstd', 'bitpack')),
  zstd_level INTEGER NOT NULL,
  records_expected INTEGER NOT NULL,
  records_stored INTEGER NOT NULL DEFAULT 0,
  chunks INTEGER NOT NULL DEFAULT 0,
  sample_bytes_stored INTEGER NOT NULL DEFAULT 0,
  sample_bytes_raw INTEGER NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL
);
CREATE TABLE scan_chunks (
  id INTEGER PRIMARY KEY,
  job_id TEXT NOT NULL REFERENCES scans(job_id) ON DELETE CASCADE,
  first_record INTEGER NOT NULL,
  record_count INTEGER NOT NULL CHECK (record_count > 0),
  u_min REAL NOT NULL,
  u_max REAL NOT NULL,
  v_min REAL NOT NULL,
  v_max REAL NOT NULL,
  records BLOB NOT NULL,
  UNIQUE (job_id, first_record)
);
CREATE TABLE scan_samples (
  chunk_id INTEGER PRIMARY KEY REFERENCES scan_chunks(id) ON DELETE CASCADE,
  raw_bytes INTEGER NOT NULL,
  data BLOB NOT NULL
);
)sql";

std::string Join(std::string_view job_reference) {
  std::string sql(kBeforeJobReference);
  sql += job_reference;
  sql += kAfterJobReference;
  return sql;
}

}  // namespace

std::string_view CreateScanTablesSql(ScanTablesHome home) {
  // Function-local, so that a migration list built during another file's
  // static initialisation finds them built.
  static const std::string kMainDatabaseSql = Join(kJobReference);
  static const std::string kScanFileSql = Join("");
  return home == ScanTablesHome::kMainDatabase ? kMainDatabaseSql
                                               : kScanFileSql;
}

}  // namespace utcell::storage
