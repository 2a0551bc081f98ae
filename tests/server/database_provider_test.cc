#include "server/database_provider.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <random>
#include <thread>

#include "storage/migrations.h"
#include "storage/scan_file.h"

namespace utcell::server {
namespace {

std::string TempDb() {
  return (std::filesystem::temp_directory_path() /
          ("provider-" + std::to_string(std::random_device()()) + ".db"))
      .string();
}

TEST(DatabaseProvider, MigratesOnOpenAndGivesEachThreadItsOwnConnection) {
  std::string path = TempDb();
  DatabaseProvider provider(path);
  storage::Database& mine = provider.ThisThread();
  EXPECT_EQ(mine.UserVersion(), storage::LatestSchemaVersion());
  EXPECT_EQ(&mine, &provider.ThisThread());
  storage::Database* other = nullptr;
  std::thread([&] { other = &provider.ThisThread(); }).join();
  EXPECT_NE(other, &mine);
  std::filesystem::remove(path);
}

TEST(DatabaseProvider, TwoProvidersOnOneThreadAreSeparate) {
  std::string a = TempDb(), b = TempDb();
  DatabaseProvider pa(a), pb(b);
  EXPECT_NE(pa.ThisThread().filename(), pb.ThisThread().filename());
  std::filesystem::remove(a);
  std::filesystem::remove(b);
}

TEST(DatabaseProvider, RefusesANonDatabaseFile) {
  std::string path = TempDb();
  { std::ofstream(path) << "this is not an SQLite file, just some text"; }
  EXPECT_THROW(DatabaseProvider{path}, storage::Error);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace utcell::server

namespace utcell::server {
namespace {

std::string Blob(std::size_t n) { return std::string(n, 'x'); }

/// Inserts `count` blobs of `bytes` each in one transaction.
void InsertBlobs(storage::Database& db, int count, std::size_t bytes) {
  storage::Transaction tx(db);
  auto s = db.Prepare("INSERT INTO quota_probe (b) VALUES (?)");
  for (int i = 0; i < count; ++i) {
    s.BindBlob(1, Blob(bytes));
    s.Run();
    s.Reset();
  }
  tx.Commit();
}

TEST(DatabaseProvider, WithoutQuotaThereIsNoPageLimitOfOurs) {
  std::string path = TempDb();
  {
    DatabaseProvider provider(path);
    EXPECT_FALSE(QuotaFreeBytes(provider.ThisThread()));
  }
  std::filesystem::remove(path);
}

TEST(DatabaseProvider, QuotaRoundsUpToWholePagesOnEveryConnection) {
  std::string path = TempDb();
  {
    // 3 MiB + 1 byte: 193 pages of 16 KiB (page_size × count ≥ the quota).
    DatabaseProvider provider(path, {.max_db_bytes = (3u << 20) + 1});
    storage::Database& mine = provider.ThisThread();
    ASSERT_EQ(mine.QueryInt64("PRAGMA page_size"), 16384);
    EXPECT_EQ(mine.QueryInt64("PRAGMA max_page_count"), 193);
    std::int64_t other = 0;
    std::thread([&] {
      other = provider.ThisThread().QueryInt64("PRAGMA max_page_count");
    }).join();
    EXPECT_EQ(other, 193);
    const auto free = QuotaFreeBytes(mine);
    ASSERT_TRUE(free);
    const std::int64_t used = mine.QueryInt64("PRAGMA page_count") -
                              mine.QueryInt64("PRAGMA freelist_count");
    EXPECT_EQ(*free, static_cast<std::uint64_t>(193 - used) * 16384);
  }
  std::filesystem::remove(path);
}

// The quota covers the database file and its scan files together: the
// file's share shrinks as scan files grow, on the next ApplyQuota (a job's
// start, RefreshQuota), and grows back when they go.
TEST(DatabaseProvider, ScanFilesCountAgainstTheQuota) {
  std::string path = TempDb();
  const storage::ScanFiles files(path);
  {
    DatabaseProvider provider(path, {.max_db_bytes = 4u << 20});
    storage::Database& db = provider.ThisThread();
    EXPECT_EQ(db.QueryInt64("PRAGMA max_page_count"), 256);
    const std::uint64_t free_alone = *QuotaFreeBytes(db);
    // 2.5 MiB of scan files: 1.5 MiB left, 96 pages of 16 KiB.
    std::filesystem::create_directories(files.directory());
    {
      std::ofstream(files.PathOf("a"), std::ios::binary)
          << std::string(2u << 20, 'a');
      std::ofstream(files.PathOf("b"), std::ios::binary)
          << std::string(512u << 10, 'b');
    }
    EXPECT_EQ(db.QueryInt64("PRAGMA max_page_count"), 256);  // until asked
    provider.RefreshQuota(db);
    EXPECT_EQ(db.QueryInt64("PRAGMA max_page_count"), 96);
    EXPECT_EQ(*QuotaFreeBytes(db), free_alone - (160u << 14));
    db.Execute("CREATE TABLE quota_probe (id INTEGER PRIMARY KEY, b BLOB)");
    // 2 MB fit in the 4 MiB quota, not beside 2.5 MiB of scan files.
    EXPECT_THROW(InsertBlobs(db, 40, 50'000), storage::Error);
    InsertBlobs(db, 10, 50'000);
    // Scan files gone, the whole quota is the file's again.
    files.Remove("a");
    files.Remove("b");
    provider.RefreshQuota(db);
    EXPECT_EQ(db.QueryInt64("PRAGMA max_page_count"), 256);
    InsertBlobs(db, 40, 50'000);
    // More scan files than the quota: the file keeps its pages and can only
    // reuse free ones (SQLite never sets max_page_count below page_count).
    std::ofstream(files.PathOf("c"), std::ios::binary)
        << std::string(5u << 20, 'c');
    ApplyQuota(db, 4u << 20);
    EXPECT_EQ(db.QueryInt64("PRAGMA max_page_count"),
              db.QueryInt64("PRAGMA page_count"));
    EXPECT_EQ(*QuotaFreeBytes(db), static_cast<std::uint64_t>(
                                       db.QueryInt64("PRAGMA freelist_count")) *
                                       16384);
    EXPECT_THROW(InsertBlobs(db, 40, 50'000), storage::Error);
  }
  std::filesystem::remove_all(files.directory());
  std::filesystem::remove(path);
  std::filesystem::remove(path + "-wal");
  std::filesystem::remove(path + "-shm");
}

TEST(DatabaseProvider, AWriteBeyondTheQuotaFailsFullAndRollsBack) {
  std::string path = TempDb();
  {
    DatabaseProvider provider(path, {.max_db_bytes = 2u << 20});
    storage::Database& db = provider.ThisThread();
    db.Execute("CREATE TABLE quota_probe (id INTEGER PRIMARY KEY, b BLOB)");
    InsertBlobs(db, 10, 50'000);  // 0.5 MB: fits
    const std::uint64_t free_before = *QuotaFreeBytes(db);
    EXPECT_LT(free_before, 2u << 20);
    // 3 MB more in one transaction does not fit: SQLITE_FULL, nothing kept.
    try {
      InsertBlobs(db, 60, 50'000);
      ADD_FAILURE() << "a 3 MB transaction fit in a 2 MiB quota";
    } catch (const storage::Error& e) {
      EXPECT_TRUE(e.is_full()) << e.what();
    }
    EXPECT_FALSE(db.InTransaction());
    EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM quota_probe"), 10);
    EXPECT_LE(
        db.QueryInt64("PRAGMA page_count") * db.QueryInt64("PRAGMA page_size"),
        std::int64_t{2} << 20);
    {
      auto check = db.Prepare("PRAGMA integrity_check");
      ASSERT_TRUE(check.Step());
      EXPECT_EQ(check.ColumnText(0), "ok");
    }  // ends the read snapshot before the writes below
    // Another thread's connection has the same bound.
    std::thread([&] {
      storage::Database& other = provider.ThisThread();
      EXPECT_THROW(InsertBlobs(other, 60, 50'000), storage::Error);
    }).join();
    // Deleted rows free pages that later writes reuse.
    db.Execute("DELETE FROM quota_probe");
    EXPECT_GT(*QuotaFreeBytes(db), free_before);
    InsertBlobs(db, 30, 50'000);
    EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM quota_probe"), 30);
  }
  std::filesystem::remove(path);
  std::filesystem::remove(path + "-wal");
  std::filesystem::remove(path + "-shm");
}

}  // namespace
}  // namespace utcell::server
