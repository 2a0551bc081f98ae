#include "storage/artifact_repository.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/ids.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "tests/storage/fake_clock.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using std::chrono::milliseconds;
using testing::FakeClock;
using testing::TempDir;

class ArtifactRepositoryTest : public ::testing::Test {
 protected:
  ArtifactRepositoryTest()
      : db_(OpenAndMigrate(":memory:")),
        jobs_(db_, clock_.clock()),
        artifacts_(db_, clock_.clock()),
        job_(jobs_.Insert({.mode = "plan", .request_json = "{}"})) {}

  FakeClock clock_;
  Database db_;
  JobRepository jobs_;
  ArtifactRepository artifacts_;
  JobRecord job_;
};

TEST_F(ArtifactRepositoryTest, PutThenGetReturnsTypeEtagAndBytes) {
  std::vector<std::byte> png = {std::byte{0x89}, std::byte{'P'}, std::byte{0},
                                std::byte{0}, std::byte{'G'}};
  const std::string etag =
      artifacts_.Put(job_.id, "cscan.png", "image/png", png);
  EXPECT_EQ(etag, ContentEtag(png));
  std::optional<Artifact> got = artifacts_.Get(job_.id, "cscan.png");
  ASSERT_TRUE(got);
  EXPECT_EQ(got->job_id, job_.id);
  EXPECT_EQ(got->name, "cscan.png");
  EXPECT_EQ(got->content_type, "image/png");
  EXPECT_EQ(got->etag, etag);
  EXPECT_EQ(got->data, png);
  EXPECT_EQ(got->created_at, "2024-05-01T12:00:00.000Z");
  EXPECT_EQ(artifacts_.Get(job_.id, "cscan.json"), std::nullopt);
  EXPECT_EQ(artifacts_.Get("other", "cscan.png"), std::nullopt);
}

// Bytes 0..n-1 of a fixed pattern, handed over in pieces of `piece`.
std::function<void(const ArtifactRepository::PieceWriter&)> Pattern(
    std::size_t n, std::size_t piece, std::size_t shift = 0) {
  return [=](const ArtifactRepository::PieceWriter& write) {
    std::vector<std::byte> buffer;
    for (std::size_t at = 0; at < n; at += piece) {
      buffer.resize(std::min(piece, n - at));
      for (std::size_t i = 0; i < buffer.size(); ++i)
        buffer[i] = static_cast<std::byte>((at + i) * 131 % 251 + shift);
      write(buffer);
    }
  };
}

std::vector<std::byte> Whole(std::size_t n) {
  std::vector<std::byte> out;
  Pattern(n, 4096)([&](std::span<const std::byte> p) {
    out.insert(out.end(), p.begin(), p.end());
  });
  return out;
}

TEST_F(ArtifactRepositoryTest, PutInPiecesStoresWhatPutStores) {
  for (std::size_t n : {std::size_t{0}, std::size_t{1}, std::size_t{70001}}) {
    const std::vector<std::byte> bytes = Whole(n);
    const std::string etag =
        artifacts_.PutInPieces(job_.id, "trajectory.bin",
                               "application/octet-stream", n, Pattern(n, 1000));
    EXPECT_EQ(etag, ContentEtag(bytes)) << n;
    const auto got = artifacts_.Get(job_.id, "trajectory.bin");
    ASSERT_TRUE(got);
    EXPECT_EQ(got->data, bytes) << n;
    EXPECT_EQ(got->etag, etag);
    EXPECT_EQ(got->content_type, "application/octet-stream");
    EXPECT_EQ(artifacts_.Stat(job_.id, "trajectory.bin")->size_bytes,
              static_cast<std::int64_t>(n));
  }
}

TEST_F(ArtifactRepositoryTest, PiecesThatDoNotAddUpAreRefusedAndRolledBack) {
  artifacts_.Put(job_.id, "trajectory.bin", "application/octet-stream",
                 Whole(10));
  const auto before = artifacts_.Get(job_.id, "trajectory.bin");
  for (int bad = 0; bad < 3; ++bad) {
    Transaction tx(db_);
    if (bad == 0) {  // fewer bytes than announced
      EXPECT_THROW(artifacts_.PutInPieces(job_.id, "trajectory.bin", "x", 500,
                                          Pattern(499, 100)),
                   Error);
    } else if (bad == 1) {  // more
      EXPECT_THROW(artifacts_.PutInPieces(job_.id, "trajectory.bin", "x", 500,
                                          Pattern(501, 100)),
                   Error);
    } else {  // the producer fails halfway
      EXPECT_THROW(artifacts_.PutInPieces(
                       job_.id, "trajectory.bin", "x", 500,
                       [&](const ArtifactRepository::PieceWriter& write) {
                         Pattern(200, 100)(write);
                         throw std::runtime_error("encoder failed");
                       }),
                   std::runtime_error);
    }
    // Nothing to roll back: PutInPieces undid its own row. The caller's
    // transaction is still usable.
    artifacts_.Put(job_.id, "other.json", "application/json", "{}");
    tx.Commit();
  }
  const auto after = artifacts_.Get(job_.id, "trajectory.bin");
  ASSERT_TRUE(after);
  EXPECT_EQ(after->data, before->data);
  EXPECT_EQ(after->etag, before->etag);
  EXPECT_THROW(
      artifacts_.PutInPieces("no-such-job", "a", "x", 3, Pattern(3, 1)), Error);
  // Outside any transaction too: no row with a zeroblob or a placeholder etag
  // is left behind.
  EXPECT_THROW(
      artifacts_.PutInPieces(job_.id, "fresh.bin", "x", 500, Pattern(499, 100)),
      Error);
  EXPECT_FALSE(artifacts_.Stat(job_.id, "fresh.bin"));
}

TEST_F(ArtifactRepositoryTest, PutInPiecesAsksForThePiecesOnce) {
  int calls = 0;
  const std::string etag = artifacts_.PutInPieces(
      job_.id, "trajectory.bin", "application/octet-stream", 70001,
      [&](const ArtifactRepository::PieceWriter& write) {
        ++calls;
        Pattern(70001, 4096)(write);
      });
  EXPECT_EQ(calls, 1);
  EXPECT_EQ(etag, ContentEtag(Whole(70001)));
  // The etag written in place is what a reader gets, in listings too.
  EXPECT_EQ(artifacts_.Stat(job_.id, "trajectory.bin")->etag, etag);
}

TEST(ArtifactPiecesTest, NeitherSideHoldsTheWholeBlob) {
  // SQLite's own heap high-water mark while a 32 MB artifact is stored: Put
  // builds the whole record (one blob-sized buffer), PutInPieces does not.
  TempDir dir;
  Database db = OpenAndMigrate(dir.File("pieces.db"));
  JobRepository jobs(db);
  ArtifactRepository artifacts(db);
  const JobRecord job = jobs.Insert({.mode = "plan", .request_json = "{}"});
  constexpr std::size_t kBytes = std::size_t{32} << 20;
  const auto high_water = [](auto&& store) {
    sqlite3_int64 current = 0, high = 0;
    sqlite3_status64(SQLITE_STATUS_MEMORY_USED, &current, &high, 1);
    store();
    sqlite3_status64(SQLITE_STATUS_MEMORY_USED, &current, &high, 0);
    return high - current;
  };
  const std::vector<std::byte> whole = Whole(kBytes);
  const sqlite3_int64 put = high_water([&] {
    Transaction tx(db);
    artifacts.Put(job.id, "a.bin", "application/octet-stream", whole);
    tx.Commit();
  });
  const sqlite3_int64 pieces = high_water([&] {
    Transaction tx(db);
    artifacts.PutInPieces(job.id, "b.bin", "application/octet-stream", kBytes,
                          Pattern(kBytes, 1 << 20));
    tx.Commit();
  });
  EXPECT_GT(put, static_cast<sqlite3_int64>(kBytes));
  EXPECT_LT(pieces, static_cast<sqlite3_int64>(kBytes / 8));
  EXPECT_EQ(artifacts.Get(job.id, "b.bin")->data, whole);
}

TEST_F(ArtifactRepositoryTest, ReplaceChangesContentAndEtag) {
  const std::string first =
      artifacts_.Put(job_.id, "report.json", "application/json", R"({"ok":1})");
  clock_.Advance(milliseconds(10));
  const std::string second = artifacts_.Put(
      job_.id, "report.json", "application/problem+json", R"({"ok":2})");
  EXPECT_NE(first, second);
  Artifact got = *artifacts_.Get(job_.id, "report.json");
  EXPECT_EQ(got.etag, second);
  EXPECT_EQ(got.content_type, "application/problem+json");
  EXPECT_EQ(got.created_at, "2024-05-01T12:00:00.010Z");
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(got.data.data()),
                        got.data.size()),
            R"({"ok":2})");
  EXPECT_EQ(artifacts_.List(job_.id).size(), 1u);
  // The etag depends on the bytes only: the same content gives the same tag
  // back.
  EXPECT_EQ(
      artifacts_.Put(job_.id, "report.json", "application/json", R"({"ok":1})"),
      first);
}

TEST_F(ArtifactRepositoryTest, ListAndStatDoNotNeedTheBytes) {
  artifacts_.Put(job_.id, "trajectory.json", "application/json", "[]");
  artifacts_.Put(job_.id, "cscan.png", "image/png", std::string(1000, 'x'));
  std::vector<ArtifactInfo> list = artifacts_.List(job_.id);
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].name, "cscan.png");  // sorted by name
  EXPECT_EQ(list[0].size_bytes, 1000);
  EXPECT_EQ(list[0].content_type, "image/png");
  EXPECT_EQ(list[1].name, "trajectory.json");
  std::optional<ArtifactInfo> stat = artifacts_.Stat(job_.id, "cscan.png");
  ASSERT_TRUE(stat);
  EXPECT_EQ(stat->etag, artifacts_.Get(job_.id, "cscan.png")->etag);
  EXPECT_EQ(stat->size_bytes, 1000);
  EXPECT_EQ(artifacts_.Stat(job_.id, "nope"), std::nullopt);
  EXPECT_TRUE(artifacts_.List("unknown-job").empty());
}

TEST_F(ArtifactRepositoryTest, EmptyArtifactIsStored) {
  artifacts_.Put(job_.id, "empty.csv", "text/csv", std::string_view());
  Artifact got = *artifacts_.Get(job_.id, "empty.csv");
  EXPECT_TRUE(got.data.empty());
  EXPECT_EQ(got.etag, ContentEtag({}));
}

TEST_F(ArtifactRepositoryTest, PutForAnUnknownJobIsAConstraintError) {
  try {
    artifacts_.Put("no-such-job", "x", "text/plain", "x");
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_TRUE(e.is_constraint());
  }
}

TEST_F(ArtifactRepositoryTest, DeleteRemovesOne) {
  artifacts_.Put(job_.id, "a", "text/plain", "1");
  artifacts_.Put(job_.id, "b", "text/plain", "2");
  EXPECT_TRUE(artifacts_.Delete(job_.id, "a"));
  EXPECT_FALSE(artifacts_.Delete(job_.id, "a"));
  EXPECT_EQ(artifacts_.List(job_.id).size(), 1u);
}

TEST_F(ArtifactRepositoryTest, DeletingTheJobCascades) {
  artifacts_.Put(job_.id, "a", "text/plain", "1");
  ASSERT_TRUE(jobs_.Delete(job_.id));
  EXPECT_EQ(artifacts_.Get(job_.id, "a"), std::nullopt);
  EXPECT_EQ(db_.QueryInt64("SELECT COUNT(*) FROM job_artifacts"), 0);
}

TEST(ArtifactVacuumTest, DeletingABigArtifactShrinksTheFileAfterVacuum) {
  TempDir dir;
  const std::string path = dir.File("artifacts.db");
  Database db = OpenAndMigrate(path);
  JobRepository jobs(db);
  ArtifactRepository artifacts(db);
  JobRecord job = jobs.Insert({.mode = "plan", .request_json = "{}"});
  std::vector<std::byte> big(8 << 20);
  std::mt19937 rng(7);
  for (std::byte& b : big) b = static_cast<std::byte>(rng());
  artifacts.Put(job.id, "ascans.bin", "application/octet-stream", big);
  db.Checkpoint();
  const auto with_blob = std::filesystem::file_size(path);
  EXPECT_GT(with_blob, 8u << 20);
  ASSERT_TRUE(jobs.Delete(job.id));
  db.Checkpoint();
  // Without the vacuum the pages are only free-listed: the file keeps its size.
  EXPECT_EQ(std::filesystem::file_size(path), with_blob);
  // 8 MiB of pages go back to the file system.
  EXPECT_GE(db.IncrementalVacuum() * db.QueryInt64("PRAGMA page_size"),
            std::int64_t{8} << 20);
  db.Checkpoint();
  EXPECT_LT(std::filesystem::file_size(path), 1u << 20);
}

// A reader reads any range of a large artifact in place; past the end is
// refused; a replaced artifact is not read from the old row.
TEST_F(ArtifactRepositoryTest, AReaderReadsRangesWithoutTheWholeBlob) {
  std::vector<std::byte> data(3 << 20);
  std::mt19937 rng(5);
  for (std::byte& b : data) b = static_cast<std::byte>(rng());
  artifacts_.Put(job_.id, "trajectory.bin", "application/octet-stream", data);
  EXPECT_FALSE(ArtifactReader::Open(db_, job_.id, "nothing.bin"));
  EXPECT_FALSE(ArtifactReader::Open(db_, "no-such-job", "trajectory.bin"));
  std::optional<ArtifactReader> reader =
      ArtifactReader::Open(db_, job_.id, "trajectory.bin");
  ASSERT_TRUE(reader);
  EXPECT_EQ(reader->size(), data.size());
  for (const auto& [offset, length] :
       {std::pair<std::size_t, std::size_t>{0, 16},
        {1'000'003, 70'000},
        {data.size() - 5, 5},
        {data.size(), 0}}) {
    std::vector<std::byte> out(length);
    reader->Read(offset, out);
    EXPECT_TRUE(std::equal(out.begin(), out.end(), data.begin() + offset))
        << offset;
  }
  std::vector<std::byte> one(1);
  EXPECT_THROW(reader->Read(data.size(), one), std::out_of_range);
  EXPECT_THROW(reader->Read(std::uint64_t{1} << 40, one), std::out_of_range);
  // Moved, it still reads; the moved-from reader closes nothing twice.
  ArtifactReader moved = std::move(*reader);
  reader.reset();
  moved.Read(7, one);
  EXPECT_EQ(one[0], data[7]);
  // Replacing the artifact expires the reader instead of serving old bytes.
  artifacts_.Put(job_.id, "trajectory.bin", "application/octet-stream",
                 std::string_view("new"));
  EXPECT_THROW(moved.Read(0, one), Error);
}

}  // namespace
}  // namespace utcell::storage
