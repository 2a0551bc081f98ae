#include "storage/migrations.h"

#include <sqlite3.h>

#include <stdexcept>
#include <string>

#include "storage/scan_schema.h"

namespace utcell::storage {
namespace {

// Version 1: parts and jobs. A job keeps its request and progress; part_id is
// set to NULL when a part is deleted (only allowed once its jobs have finished;
// see PartRepository::Delete), so finished jobs outlive their part.
constexpr std::string_view kV1 = R"sql(
CREATE TABLE parts (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  name TEXT NOT NULL,
  shape_type TEXT NOT NULL,
  spec_json TEXT NOT NULL,
  mesh BLOB NULL,
  created_at TEXT NOT NULL
);
CREATE TABLE jobs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  mode TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN ('queued', 'planning', 'scanning',
      'imaging', 'completed', 'failed', 'cancelled')),
  request_json TEXT NOT NULL,
  part_id TEXT NULL REFERENCES parts(id) ON DELETE SET NULL,
  points_done INTEGER NOT NULL DEFAULT 0,
  points_total INTEGER NOT NULL DEFAULT 0,
  progress_fraction REAL NOT NULL DEFAULT 0,
  error_json TEXT NULL,
  checkpoint_json TEXT NULL,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  created_at TEXT NOT NULL,
  started_at TEXT NULL,
  finished_at TEXT NULL
);
CREATE INDEX jobs_by_state ON jobs (state, seq);
CREATE INDEX jobs_by_part ON jobs (part_id);
)sql";

// Version 2: results of a job (trajectory, report, images), deleted with the
// job.
constexpr std::string_view kV2 = R"sql(
CREATE TABLE job_artifacts (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  content_type TEXT NOT NULL,
  etag TEXT NOT NULL,
  data BLOB NOT NULL,
  created_at TEXT NOT NULL,
  PRIMARY KEY (job_id, name)
);
)sql";

// Version 3: the rows written by diagnostic (queue self-test) jobs, one per
// step, in the step's checkpoint transaction, so a test can prove no step ran
// twice or was lost.
constexpr std::string_view kV3 = R"sql(
CREATE TABLE diagnostic_steps (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  step INTEGER NOT NULL,
  PRIMARY KEY (job_id, step)
);
)sql";

// Version 4: the A-scans of scan jobs (storage/scan_repository.h), created
// from the one definition of the scan tables (storage/scan_schema.h) in
// SchemaMigrations(). Released with CHECK (compression IN ('none', 'zstd')),
// which version 5 widens in place; the shared text has the widened CHECK.
// Both paths end at the same sqlite_schema text, byte for byte
// (tests/storage/migrations_test.cc), so a database's history does not show
// in its schema.

// Version 5: the "bitpack" sample codec (storage/sample_codec.h). The CHECK
// on scans.compression is widened in place, as SQLite's ALTER TABLE
// documentation describes for constraint changes that leave every stored
// row valid: rebuilding the table instead would cascade-delete the chunks
// (foreign keys cannot be switched off inside the migration's transaction).
// Editing sqlite_schema bumps the schema cookie, so other connections reload.
// On a database whose version 4 already allows "bitpack" (every database
// created since the scan tables have one definition) the replace finds
// nothing and leaves the text as it was.
constexpr std::string_view kV5 = R"sql(
PRAGMA writable_schema = ON;
UPDATE sqlite_schema
   SET sql = replace(sql,
                     'CHECK (compression IN (''none'', ''zstd''))',
                     'CHECK (compression IN (''none'', ''zstd'', ''bitpack''))')
 WHERE type = 'table' AND name = 'scans';
PRAGMA writable_schema = OFF;
PRAGMA writable_schema = RESET;
)sql";

// Version 6: an artifact's bytes become the last column of its row, so that
// a large one (a scan's trajectory.bin is 144 MB for 350 k points) can be
// inserted as a zeroblob and written piece by piece with incremental blob
// I/O: SQLite keeps a zeroblob unexpanded only at the end of the record. No
// table references job_artifacts, so rebuilding it deletes nothing else.
constexpr std::string_view kV6 = R"sql(
CREATE TABLE job_artifacts_v6 (
  job_id TEXT NOT NULL REFERENCES jobs(id) ON DELETE CASCADE,
  name TEXT NOT NULL,
  content_type TEXT NOT NULL,
  etag TEXT NOT NULL,
  created_at TEXT NOT NULL,
  data BLOB NOT NULL,
  PRIMARY KEY (job_id, name)
);
INSERT INTO job_artifacts_v6 (job_id, name, content_type, etag, created_at,
                              data)
  SELECT job_id, name, content_type, etag, created_at, data
    FROM job_artifacts;
DROP TABLE job_artifacts;
ALTER TABLE job_artifacts_v6 RENAME TO job_artifacts;
)sql";

// Version 7: cells as resources (storage/cell_repository.h, docs/cells.md).
// A cell is a row of `cells` and its versions, each the canonical JSON of its
// description; a change adds a version, current_version names the one jobs
// get. The built-in cell of seed 000 is a row too (builtin = 1, no stored
// version: its description is the code's), so that it lists and pages like
// the others. A calibration computed in a cell is kept with its verdict; an
// accepted one names the version it made.
constexpr std::string_view kV7 = R"sql(
CREATE TABLE cells (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  name TEXT NOT NULL,
  builtin INTEGER NOT NULL DEFAULT 0,
  current_version INTEGER NOT NULL,
  created_at TEXT NOT NULL,
  updated_at TEXT NOT NULL
);
CREATE TABLE cell_versions (
  cell_id TEXT NOT NULL REFERENCES cells(id) ON DELETE CASCADE,
  version INTEGER NOT NULL,
  body_json TEXT NOT NULL,
  note TEXT NOT NULL,
  created_at TEXT NOT NULL,
  PRIMARY KEY (cell_id, version)
);
CREATE TABLE cell_calibrations (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  cell_id TEXT NOT NULL REFERENCES cells(id) ON DELETE CASCADE,
  kind TEXT NOT NULL CHECK (kind IN ('robots', 'workpiece')),
  accepted INTEGER NOT NULL,
  version INTEGER NULL,
  result_json TEXT NOT NULL,
  created_at TEXT NOT NULL
);
CREATE INDEX cell_calibrations_by_cell ON cell_calibrations (cell_id, seq);
INSERT INTO cells (id, name, builtin, current_version, created_at, updated_at)
  VALUES ('dual_staubli', 'dual_staubli (seed 000)', 1, 1,
          '2026-01-01T00:00:00.000Z', '2026-01-01T00:00:00.000Z');
)sql";

// Version 8: uploaded robot programs (storage/program_repository.h,
// docs/programs.md): the zip as uploaded, its content hash and what the
// VAL3 reader found in it (summary_json), for scan jobs of motion "val3".
constexpr std::string_view kV8 = R"sql(
CREATE TABLE programs (
  seq INTEGER PRIMARY KEY AUTOINCREMENT,
  id TEXT NOT NULL UNIQUE,
  name TEXT NOT NULL,
  checksum TEXT NOT NULL,
  summary_json TEXT NOT NULL,
  zip BLOB NOT NULL,
  created_at TEXT NOT NULL
);
)sql";

void CheckOrder(std::span<const Migration> migrations) {
  int expected = 1;
  for (const Migration& m : migrations) {
    if (m.version != expected) {
      throw std::invalid_argument(
          "migrations must have versions 1, 2, 3, ... in order; found " +
          std::to_string(m.version) + " where " + std::to_string(expected) +
          " was expected");
    }
    ++expected;
  }
}

}  // namespace

std::span<const Migration> SchemaMigrations() {
  // Function-local: step 4's text is built at run time (scan_schema.cc).
  static const std::string_view kV4 =
      CreateScanTablesSql(ScanTablesHome::kMainDatabase);
  static const Migration kMigrations[] = {
      {1, kV1}, {2, kV2}, {3, kV3}, {4, kV4},
      {5, kV5}, {6, kV6}, {7, kV7}, {8, kV8},
  };
  return kMigrations;
}

int LatestSchemaVersion() { return SchemaMigrations().back().version; }

MigrationResult Migrate(Database& db, std::span<const Migration> migrations) {
  CheckOrder(migrations);
  const int latest = migrations.empty() ? 0 : migrations.back().version;
  const int from = db.UserVersion();
  int current = from;
  if (current > latest) {
    throw Error(ErrorKind::kSchemaTooNew, SQLITE_ERROR,
                "database schema version " + std::to_string(current) +
                    " is newer than this server supports (" +
                    std::to_string(latest) +
                    "); upgrade utcell or use another --db");
  }
  for (const Migration& m : migrations) {
    if (m.version <= current) continue;
    Transaction tx(db);
    // Another process may have migrated while this one waited for the lock.
    const int now = db.UserVersion();
    if (now >= m.version) {
      current = now;
      continue;
    }
    try {
      db.Execute(m.sql);
    } catch (const Error& e) {
      throw Error(e.kind(), e.extended_code(),
                  "migration to schema version " + std::to_string(m.version) +
                      " failed: " + e.message(),
                  e.sql());
    }
    db.SetUserVersion(m.version);
    tx.Commit();
    current = m.version;
  }
  return {from, current};
}

MigrationResult Migrate(Database& db) {
  // A scan file (storage/scan_file.h) has versions of its own: the main
  // schema's steps must not run on it.
  if (db.QueryInt64("PRAGMA application_id") == kScanFileApplicationId)
    throw Error(SQLITE_NOTADB, "'" + db.filename() +
                                   "' is a utcell scan file, not a database");
  return Migrate(db, SchemaMigrations());
}

Database OpenAndMigrate(const std::string& path, OpenOptions options) {
  Database db(path, options);
  Migrate(db);
  return db;
}

}  // namespace utcell::storage
