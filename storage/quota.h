#pragma once

#include <cstdint>
#include <optional>

#include "storage/database.h"

namespace utcell::storage {

// The --max-db-bytes quota: the database file and its scan files
// (storage/scan_file.h) together, enforced per connection with SQLite's
// max_page_count.

/// Sets `db`'s PRAGMA max_page_count to what `max_db_bytes` leaves the
/// database file once its scan files are counted, rounded up to whole pages
/// (page_size × count ≥ the bytes left), at least one page; SQLite never sets
/// it below the file's page count. Does nothing when max_db_bytes is 0.
/// max_page_count is per connection and not stored in the file, so every
/// connection needs it, and again when the scan files have changed. Throws
/// storage::Error.
void ApplyQuota(Database& db, std::uint64_t max_db_bytes);

/// Bytes the database and its scan files may still grow by under `db`'s
/// max_page_count as the last ApplyQuota set it (free pages inside the file
/// count as space), or nullopt when the connection has no quota (SQLite's
/// default maximum). For the submission-time check beside the file system's
/// free space, and for the cap of a scan file: call ApplyQuota first. Throws
/// storage::Error.
std::optional<std::uint64_t> QuotaFreeBytes(Database& db);

}  // namespace utcell::storage
