#include "storage/checkpointer.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using testing::TempDir;

constexpr int kBatches = 20;
constexpr int kRowsPerBatch = 10;
constexpr std::size_t kBlobBytes = 64 * 1024;

// Writes kBatches transactions of kRowsPerBatch 64 kB blobs (12.8 MB in all);
// between batches, `between` runs.
template <typename F>
void WriteBatches(Database& db, F&& between) {
  db.Execute("CREATE TABLE blobs (id INTEGER PRIMARY KEY, data BLOB)");
  const std::string blob(kBlobBytes, 'x');
  for (int b = 0; b < kBatches; ++b) {
    Transaction tx(db);
    auto s = db.Cached("INSERT INTO blobs (data) VALUES (:data)");
    for (int r = 0; r < kRowsPerBatch; ++r) {
      s->BindBlob(":data", blob);
      s->Run();
      s->Reset();
    }
    tx.Commit();
    between();
  }
}

std::uintmax_t WalBytes(const std::string& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path + "-wal", ec);
  return ec ? 0 : size;
}

// Waits (at most 10 s) until `c` has run `n` checkpoints after this call.
void AwaitCheckpoints(const BackgroundCheckpointer& c, int n) {
  const std::int64_t before = c.checkpoints();
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (c.checkpoints() < before + n &&
         std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
}

// A commit far above the checkpoint threshold under DeferredCheckpoint stays
// in the WAL (the database file does not grow; without the guard its COMMIT
// copies it), with the threshold back afterwards; CheckpointOnThread then
// copies all of it into the file, and the data reads the same.
TEST(CheckpointOnThread, CopiesADeferredCommitIntoTheFile) {
  TempDir dir;
  const std::vector<std::byte> big(24 << 20, std::byte{7});  // > 1000 pages
  const auto commit_big = [&](Database& db) {
    Transaction tx(db);
    Statement s = db.Prepare("INSERT INTO t VALUES (?)");
    s.BindBlob(1, big);
    s.Run();
    tx.Commit();
  };
  {
    const std::string path = dir.File("plain.db");
    Database db(path);
    db.Execute("CREATE TABLE t (b BLOB)");
    commit_big(db);
    EXPECT_GT(std::filesystem::file_size(path), big.size());
  }
  const std::string path = dir.File("deferred.db");
  Database db(path);
  db.Execute("CREATE TABLE t (b BLOB)");
  db.Checkpoint();
  const auto before = std::filesystem::file_size(path);
  ASSERT_EQ(db.QueryInt64("PRAGMA wal_autocheckpoint"), 1000);
  {
    DeferredCheckpoint defer(db);
    EXPECT_EQ(db.QueryInt64("PRAGMA wal_autocheckpoint"), 0);
    commit_big(db);
  }
  EXPECT_EQ(db.QueryInt64("PRAGMA wal_autocheckpoint"), 1000);
  EXPECT_EQ(std::filesystem::file_size(path), before);
  CheckpointOnThread checkpoint(db);
  EXPECT_TRUE(checkpoint.Wait());
  EXPECT_TRUE(checkpoint.Wait());  // again: the same answer
  EXPECT_GT(std::filesystem::file_size(path), big.size());
  EXPECT_EQ(db.QueryInt64("SELECT length(b) FROM t"),
            static_cast<std::int64_t>(big.size()));
}

TEST(CheckpointOnThread, DoesNothingForAnInMemoryDatabase) {
  Database db(":memory:");
  CheckpointOnThread checkpoint(db);
  EXPECT_FALSE(checkpoint.Wait());
}

TEST(BackgroundCheckpointer, KeepsTheWalSmallBelowTheWritersOwnInterval) {
  TempDir dir;
  const std::string path = dir.File("a.db");
  Database db(path);
  {
    // The writer's own checkpoint is far off (12.8 MB of writes never reach
    // it): only the thread's passive ones keep the WAL small.
    const std::int64_t page = db.QueryInt64("PRAGMA page_size");
    BackgroundCheckpointer checkpointer(db, std::chrono::milliseconds(2),
                                        /*restart_bytes=*/1000000 * page);
    EXPECT_EQ(db.QueryInt64("PRAGMA wal_autocheckpoint"), 1000000);
    // A checkpoint that started before the commit may miss it; the second
    // one after it does not.
    WriteBatches(db, [&] { AwaitCheckpoints(checkpointer, 2); });
    EXPECT_GE(checkpointer.checkpoints(), 2 * kBatches);
    EXPECT_EQ(checkpointer.last_error(), "");
    EXPECT_GT(checkpointer.max_wal_frames(), 0);
  }
  // The WAL restarted after every backfilled batch: a couple of batches at
  // most, of the 12.8 MB written.
  EXPECT_LT(WalBytes(path), 3u * kRowsPerBatch * kBlobBytes);
  EXPECT_EQ(db.QueryInt64("PRAGMA wal_autocheckpoint"), 1000);
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM blobs"),
            kBatches * kRowsPerBatch);
  Statement check = db.Prepare("PRAGMA integrity_check");
  ASSERT_TRUE(check.Step());
  EXPECT_EQ(check.ColumnTextView(0), "ok");
}

TEST(BackgroundCheckpointer, BoundsTheWalUnderAWriterThatNeverPauses) {
  // No pause between the batches, a checkpoint thread too slow to keep up
  // (one a second): the writer's own checkpoint at 400 kB of pages (about
  // 0.6 batch) bounds the WAL.
  TempDir dir;
  const std::string path = dir.File("c.db");
  Database db(path);
  {
    BackgroundCheckpointer checkpointer(db, std::chrono::milliseconds(1000),
                                        /*restart_bytes=*/400 << 10);
    WriteBatches(db, [] {});
    EXPECT_EQ(checkpointer.last_error(), "");
  }
  EXPECT_LT(WalBytes(path), 3u * kRowsPerBatch * kBlobBytes);
  Statement check = db.Prepare("PRAGMA integrity_check");
  ASSERT_TRUE(check.Step());
  EXPECT_EQ(check.ColumnTextView(0), "ok");
}

TEST(BackgroundCheckpointer, WithoutItTheSameWritesGrowTheWal) {
  // The control for the test above: no checkpoints at all.
  TempDir dir;
  const std::string path = dir.File("b.db");
  Database db(path);
  db.Execute("PRAGMA wal_autocheckpoint = 0");
  WriteBatches(db, [] {});
  EXPECT_GT(WalBytes(path), 1u * kBatches * kRowsPerBatch * kBlobBytes);
}

TEST(BackgroundCheckpointer, DoesNothingForAnInMemoryDatabase) {
  Database db(":memory:");
  BackgroundCheckpointer checkpointer(db);
  EXPECT_EQ(checkpointer.checkpoints(), 0);
}

}  // namespace
}  // namespace utcell::storage
