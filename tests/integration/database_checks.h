// What an integration test reads straight from the server's SQLite files,
// while the server runs or after it was killed: PRAGMA integrity_check and
// the stored records of a scan job (in its scan file). Shared by the
// scan-job, job-queue and fault tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "storage/database.h"
#include "storage/scan_file.h"

namespace utcell::testing {

/// What the SQLite file says about a job's stored records.
struct StoredRecords {
  std::int64_t records = 0;  ///< sum of scan_chunks.record_count
  std::int64_t chunks = 0;
  bool contiguous = true;  ///< chunk i starts where chunk i−1 ended, from 0
  std::int64_t scans_row = -1;  ///< scans.records_stored, −1 without a row
};

/// How a check opens a file. A scan file killed in a commit has a hot
/// journal, which only a writer can roll back (as the server's next open
/// does), so scan files are opened for writing, keeping their journal mode.
inline storage::Database OpenToCheck(const std::filesystem::path& path,
                                     const std::filesystem::path& main) {
  if (path == main)
    return storage::Database(path.string(),
                             {.mode = storage::OpenOptions::Mode::kReadOnly});
  return storage::Database(path.string(),
                           {.mode = storage::OpenOptions::Mode::kReadWrite,
                            .page_size = 0,
                            .journal = storage::OpenOptions::Journal::kRollback,
                            .application_id = storage::kScanFileApplicationId});
}

/// The file that holds the job's scan: its scan file (storage/scan_file.h)
/// when there is one, else the database itself.
inline std::filesystem::path ScanPath(const std::filesystem::path& path,
                                      const std::string& job_id) {
  const storage::ScanFiles files(path.string());
  return files.Exists(job_id) ? files.PathOf(job_id) : path;
}

inline StoredRecords ReadStored(const std::filesystem::path& path,
                                const std::string& job_id) {
  storage::Database db = OpenToCheck(ScanPath(path, job_id), path);
  StoredRecords out;
  auto s = db.Prepare(
      "SELECT first_record, record_count FROM scan_chunks WHERE job_id = ? "
      "ORDER BY first_record");
  s.BindText(1, job_id);
  std::int64_t next = 0;
  while (s.Step()) {
    if (s.ColumnInt64(0) != next) out.contiguous = false;
    next = s.ColumnInt64(0) + s.ColumnInt64(1);
    out.records += s.ColumnInt64(1);
    ++out.chunks;
  }
  auto info = db.Prepare("SELECT records_stored FROM scans WHERE job_id = ?");
  info.BindText(1, job_id);
  if (info.Step()) out.scans_row = info.ColumnInt64(0);
  return out;
}

/// PRAGMA integrity_check's first row: "ok" for a sound database file and
/// sound scan files, else the first failing file and its answer.
inline std::string Integrity(const std::filesystem::path& path) {
  std::vector<std::filesystem::path> files = {path};
  const storage::ScanFiles scan_files(path.string());
  for (const std::string& id : scan_files.JobIds())
    files.push_back(scan_files.PathOf(id));
  for (const auto& file : files) {
    storage::Database db = OpenToCheck(file, path);
    auto s = db.Prepare("PRAGMA integrity_check");
    const std::string result = s.Step() ? s.ColumnText(0) : "no result";
    if (result != "ok") return file.string() + ": " + result;
  }
  return "ok";
}

}  // namespace utcell::testing
