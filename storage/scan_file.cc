#include "storage/scan_file.h"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <fstream>
#include <iterator>
#include <stdexcept>
#include <string>
#include <system_error>

#include "storage/scan_schema.h"

namespace utcell::storage {

namespace {

bool ValidJobId(std::string_view id) {
  if (id.empty() || id.size() > 64) return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                    (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

// A file is a scan file, or new (no schema yet); anything else is refused
// before a migration could write into it.
void CheckApplicationId(Database& db, const std::filesystem::path& path) {
  const std::int64_t id = db.QueryInt64("PRAGMA application_id");
  if (id == kScanFileApplicationId) return;
  if (id == 0 && db.UserVersion() == 0 &&
      db.QueryInt64("SELECT count(*) FROM sqlite_schema") == 0)
    return;
  throw Error(SQLITE_NOTADB,
              "'" + path.string() +
                  "' is not a utcell scan file (application_id " +
                  std::to_string(id) + ")");
}

void SyncDirectory(const std::filesystem::path& directory) {
  const int fd = ::open(directory.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0)
    throw Error(SQLITE_IOERR, "cannot open the directory '" +
                                  directory.string() + "' to sync it");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0)
    throw Error(SQLITE_IOERR,
                "cannot sync the directory '" + directory.string() + "'");
}

}  // namespace

std::span<const Migration> ScanFileMigrations() {
  // Version 1: the scan tables (storage/scan_schema.h) for one job, marked as
  // a scan file in the same transaction. Function-local: its text is built at
  // run time.
  static const std::string kV1 =
      "PRAGMA application_id = " + std::to_string(kScanFileApplicationId) +
      ";" + std::string(CreateScanTablesSql(ScanTablesHome::kScanFile));
  static const Migration kMigrations[] = {{1, kV1}};
  return kMigrations;
}

ScanFiles::ScanFiles(const std::string& main_path) {
  if (main_path.empty() || main_path == ":memory:" ||
      main_path.rfind("file:", 0) == 0)
    return;
  directory_ = std::filesystem::path(main_path + ".scans");
}

std::filesystem::path ScanFiles::PathOf(std::string_view job_id) const {
  if (!enabled())
    throw std::invalid_argument("an in-memory database has no scan files");
  if (!ValidJobId(job_id))
    throw std::invalid_argument("'" + std::string(job_id) +
                                "' is not a job id that names a scan file");
  return directory_ / (std::string(job_id) + ".db");
}

bool ScanFiles::Exists(std::string_view job_id) const {
  std::error_code ec;
  return std::filesystem::exists(PathOf(job_id), ec);
}

Database ScanFiles::OpenForWriting(std::string_view job_id,
                                   std::uint64_t max_bytes) const {
  const std::filesystem::path path = PathOf(job_id);
  std::error_code ec;
  const bool new_directory =
      std::filesystem::create_directories(directory_, ec);
  if (ec)
    throw Error(SQLITE_CANTOPEN, "cannot create the scan file directory '" +
                                     directory_.string() +
                                     "': " + ec.message());
  // The directory's own name, in the database's directory, is as easily lost
  // as a file's (below).
  if (new_directory)
    SyncDirectory(directory_.parent_path().empty() ? std::filesystem::path(".")
                                                   : directory_.parent_path());
  OpenOptions options;
  options.page_size = kScanFilePageSize;
  options.journal = OpenOptions::Journal::kRollback;
  options.application_id = kScanFileApplicationId;
  const bool created = !std::filesystem::exists(path, ec);
  Database db(path.string(), options);
  CheckApplicationId(db, path);
  Migrate(db, ScanFileMigrations());
  // SQLite syncs the file's contents, not the directory entry that names a
  // new file: without this a power cut could lose a whole scan file whose
  // commits had all been synced.
  if (created) SyncDirectory(directory_);
  if (max_bytes > 0) {
    const auto page =
        static_cast<std::uint64_t>(db.QueryInt64("PRAGMA page_size"));
    const std::uint64_t pages = std::max<std::uint64_t>(1, max_bytes / page);
    // A number from code, not input (PRAGMA takes no bound parameters).
    db.QueryInt64("PRAGMA max_page_count = " + std::to_string(pages));
  }
  return db;
}

std::optional<Database> ScanFiles::OpenForReading(
    std::string_view job_id) const {
  if (!enabled() || !ValidJobId(job_id) || !Exists(job_id)) return std::nullopt;
  const std::filesystem::path path = PathOf(job_id);
  Database db(path.string(), {.mode = OpenOptions::Mode::kReadOnly});
  CheckApplicationId(db, path);
  return db;
}

bool ScanFiles::Remove(std::string_view job_id) const {
  const std::filesystem::path path = PathOf(job_id);
  std::filesystem::remove(path.string() + "-journal");
  return std::filesystem::remove(path);
}

std::vector<std::string> ScanFiles::JobIds() const {
  std::vector<std::string> ids;
  if (!enabled()) return ids;
  std::error_code ec;
  for (const auto& entry :
       std::filesystem::directory_iterator(directory_, ec)) {
    const std::filesystem::path& p = entry.path();
    if (p.extension() != ".db") continue;
    const std::string stem = p.stem().string();
    if (ValidJobId(stem)) ids.push_back(stem);
  }
  return ids;
}

int ScanFiles::RollBackInterrupted(
    std::vector<std::pair<std::string, std::string>>* failed) const {
  int rolled_back = 0;
  for (const std::string& id : JobIds()) {
    // PERSIST zeroes the header when a transaction ends; SQLite rolls a
    // journal back only when its header is not zero.
    std::ifstream journal(PathOf(id).string() + "-journal", std::ios::binary);
    char header[8] = {};
    if (!journal.read(header, sizeof header)) continue;
    if (std::all_of(std::begin(header), std::end(header),
                    [](char c) { return c == 0; }))
      continue;
    try {
      OpenForWriting(id);  // its migration's first read rolls it back
      ++rolled_back;
    } catch (const Error& e) {
      if (failed) failed->emplace_back(id, e.what());
    }
  }
  return rolled_back;
}

std::uint64_t ScanFiles::TotalBytes() const {
  std::uint64_t total = 0;
  if (!enabled()) return total;
  std::error_code ec;
  for (const auto& entry :
       std::filesystem::directory_iterator(directory_, ec)) {
    std::error_code size_ec;
    const auto size = entry.file_size(size_ec);
    if (!size_ec) total += size;
  }
  return total;
}

ScanSource::ScanSource(Database& main, std::string_view job_id) : main_(main) {
  const ScanFiles files(main.filename());
  if (files.enabled()) file_ = files.OpenForReading(job_id);
}

}  // namespace utcell::storage
