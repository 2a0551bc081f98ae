#pragma once

// Schema versions. The version lives in the database (PRAGMA user_version); the
// migrations live here, in code, in order. Opening a database runs every
// migration above its version, one transaction per step; a database newer than
// the code is refused.

#include <span>
#include <string>
#include <string_view>

#include "storage/database.h"

namespace utcell::storage {

/// One step: `sql` (one or more statements, DDL only) brings the schema from
/// version - 1 to `version`.
struct Migration {
  int version;
  std::string_view sql;
};

/// utcell's schema history: parts, jobs, job_artifacts. Append only: never edit
/// a released step, add a new one.
std::span<const Migration> SchemaMigrations();

/// The version SchemaMigrations() ends at.
int LatestSchemaVersion();

/// What Migrate did.
struct MigrationResult {
  int from_version;
  int to_version;
};

/// Brings `db` to the last version of `migrations` (ascending, contiguous
/// versions starting at 1). Each step runs in its own Transaction together with
/// the new user_version, so a failing step leaves the database at the previous
/// version. Throws std::invalid_argument if `migrations` is not ordered that
/// way; Error of kind kSchemaTooNew, message "database schema version N is
/// newer than this server supports (M); upgrade utcell or use another --db", if
/// the database is newer; Error (the SQLite failure, message prefixed
/// "migration to schema version N failed: ") if a step fails. Must not be
/// called inside a transaction.
MigrationResult Migrate(Database& db, std::span<const Migration> migrations);

/// Migrate(db, SchemaMigrations()); throws Error (SQLITE_NOTADB) for a scan
/// file (storage/scan_file.h), whose schema is not this one.
MigrationResult Migrate(Database& db);

/// Opens `path` and migrates it to the latest schema. Throws as Database and
/// Migrate do.
Database OpenAndMigrate(const std::string& path, OpenOptions options = {});

}  // namespace utcell::storage
