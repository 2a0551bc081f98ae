#pragma once

// The scan tables as a database's sqlite_schema holds them, for tests that
// check a database has the one definition of storage/scan_schema.h.

#include <string>
#include <string_view>

#include "storage/database.h"
#include "storage/scan_schema.h"

namespace utcell::storage::testing {

/// Every sqlite_schema row of `scans`, `scan_chunks` and `scan_samples`
/// (tables and their automatic indexes), one "type name: sql" line each, in
/// name order: the text SQLite keeps, so two databases compare byte for byte.
inline std::string ScanTablesSchema(Database& db) {
  Statement s = db.Prepare(
      "SELECT type, name, coalesce(sql, '') FROM sqlite_schema "
      "WHERE tbl_name IN ('scans', 'scan_chunks', 'scan_samples') "
      "ORDER BY name");
  std::string schema;
  while (s.Step())
    schema +=
        s.ColumnText(0) + " " + s.ColumnText(1) + ": " + s.ColumnText(2) + "\n";
  return schema;
}

/// ScanTablesSchema of an empty database given CreateScanTablesSql(home).
inline std::string ScanTablesSchemaOf(ScanTablesHome home) {
  Database db(":memory:");
  db.Execute(CreateScanTablesSql(home));
  return ScanTablesSchema(db);
}

/// The scan tables as two earlier releases created them, before they had one
/// definition (storage/scan_schema.h): a database or scan file those releases
/// wrote has this text, so it is frozen here, not derived from the code. Both
/// had the same `scan_chunks` and `scan_samples`.
inline constexpr std::string_view kReleasedChunkTables =
    R"sql(CREATE TABLE scan_chunks (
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

/// Step 4 of the main database's migrations as released.
inline std::string ReleasedMainDatabaseV4ScanTables() {
  return std::string(R"sql(
CREATE TABLE scans (
  job_id TEXT PRIMARY KEY REFERENCES jobs(id) ON DELETE CASCADE,
  settings_json TEXT NOT NULL,
  samples_per_record INTEGER NOT NULL CHECK (samples_per_record > 0),
  record_layout INTEGER NOT NULL,
  compression TEXT NOT NULL CHECK (compression IN ('none', 'zstd')),
  zstd_level INTEGER NOT NULL,
  records_expected INTEGER NOT NULL,
  records_stored INTEGER NOT NULL DEFAULT 0,
  chunks INTEGER NOT NULL DEFAULT 0,
  sample_bytes_stored INTEGER NOT NULL DEFAULT 0,
  sample_bytes_raw INTEGER NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL
);
)sql") + std::string(kReleasedChunkTables);
}

/// Step 1 of a scan file's schema as released.
inline std::string ReleasedScanFileV1() {
  return std::string(R"sql(
PRAGMA application_id = 1970557763;
CREATE TABLE scans (
  job_id TEXT PRIMARY KEY,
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
)sql") + std::string(kReleasedChunkTables);
}

}  // namespace utcell::storage::testing
