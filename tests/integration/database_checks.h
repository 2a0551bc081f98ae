// What an integration test reads straight from the server's SQLite file, read
// only (the server may be running or killed): PRAGMA integrity_check and the
// stored records of a scan job. Shared by the scan-job, job-queue and fault
// tests.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "storage/database.h"

namespace utcell::testing {

/// What the SQLite file says about a job's stored records.
struct StoredRecords {
  std::int64_t records = 0;  ///< sum of scan_chunks.record_count
  std::int64_t chunks = 0;
  bool contiguous = true;  ///< chunk i starts where chunk i−1 ended, from 0
  std::int64_t scans_row = -1;  ///< scans.records_stored, −1 without a row
};

inline StoredRecords ReadStored(const std::filesystem::path& path,
                                const std::string& job_id) {
  storage::Database db(path.string(),
                       {.mode = storage::OpenOptions::Mode::kReadOnly});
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

/// PRAGMA integrity_check's first row: "ok" for a sound file.
inline std::string Integrity(const std::filesystem::path& path) {
  storage::Database db(path.string(),
                       {.mode = storage::OpenOptions::Mode::kReadOnly});
  auto s = db.Prepare("PRAGMA integrity_check");
  return s.Step() ? s.ColumnText(0) : "no result";
}

}  // namespace utcell::testing
