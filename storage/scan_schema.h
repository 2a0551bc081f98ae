#pragma once

// The scan tables (`scans`, `scan_chunks`, `scan_samples`; rows written and
// read by storage/scan_repository.h) have two homes: the main database, which
// keeps the scans of an in-memory server and of jobs stored before scan files
// existed, and each job's scan file (storage/scan_file.h). ScanRepository reads
// both with the same statements, so the tables must be the same in both; this
// is their one definition, used by both schema histories.

#include <cstdint>
#include <string_view>

namespace utcell::storage {

/// The PRAGMA application_id that marks a scan file (storage/scan_file.h):
/// ScanFiles refuses a file with a schema but without it (a main database),
/// and Migrate(Database&) refuses one with it.
inline constexpr std::int32_t kScanFileApplicationId = 0x75745343;  // "utSC"

/// Where a copy of the scan tables lives.
enum class ScanTablesHome {
  /// The main database (step 4 of SchemaMigrations()): `scans.job_id`
  /// references `jobs(id)` ON DELETE CASCADE, so deleting a job deletes its
  /// scan.
  kMainDatabase,
  /// A job's scan file (step 1 of ScanFileMigrations()): the job's row lives
  /// in the main database and deleting the job unlinks the file, so
  /// `scans.job_id` references nothing.
  kScanFile,
};

/// The statements (DDL only) that create the three scan tables in `home`; the
/// two homes' texts differ only in the reference of `scans.job_id`. SQLite
/// keeps each CREATE's text in sqlite_schema, and both schema histories'
/// released steps run this text, so it must never change: change the scan
/// tables with a new step appended to both histories (e.g. one ALTER TABLE
/// text defined here). The view is valid for the life of the program.
std::string_view CreateScanTablesSql(ScanTablesHome home);

}  // namespace utcell::storage
