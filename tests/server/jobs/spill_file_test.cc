#include "server/jobs/spill_file.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "storage/artifact_repository.h"
#include "storage/ids.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"

namespace utcell::jobs {
namespace {

std::span<const std::byte> Bytes(const std::string& s) {
  return std::as_bytes(std::span<const char>(s));
}

std::string Read(const SpillFile& f, std::uint64_t offset, std::size_t n) {
  std::string out(n, '?');
  f.ReadAt(offset, std::as_writable_bytes(std::span<char>(out)));
  return out;
}

class SpillFileTest : public ::testing::Test {
 protected:
  SpillFileTest()
      : dir_(std::filesystem::temp_directory_path() /
             ("utcell-spill-test-" + std::to_string(::getpid()))) {
    std::filesystem::create_directories(dir_);
  }
  ~SpillFileTest() override { std::filesystem::remove_all(dir_); }
  std::filesystem::path dir_;
};

// Written out of order, the bytes read back in order; a gap reads as zeros;
// the file has no name in its directory at any time.
TEST_F(SpillFileTest, WritesAtOffsetsAndReadsBackInOrder) {
  SpillFile f(dir_);
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
  f.WriteAt(10, Bytes("world"));
  f.WriteAt(0, Bytes("hello"));
  EXPECT_EQ(f.size(), 15u);
  EXPECT_EQ(Read(f, 0, 5), "hello");
  EXPECT_EQ(Read(f, 5, 5), std::string(5, '\0'));
  EXPECT_EQ(Read(f, 10, 5), "world");
  f.WriteAt(3, Bytes("LO"));  // overwrite inside
  EXPECT_EQ(Read(f, 0, 5), "helLO");
  EXPECT_EQ(f.size(), 15u);
  // Past the end of what was written.
  EXPECT_THROW(Read(f, 12, 4), std::out_of_range);
  EXPECT_THROW(Read(f, 16, 0), std::out_of_range);
  EXPECT_EQ(Read(f, 15, 0), "");
  // Several MiB, in pieces out of order, as a trajectory's sections grow.
  SpillFile big(dir_);
  const std::size_t piece = 1 << 16, pieces = 64;
  for (std::size_t k = pieces; k-- > 0;)
    big.WriteAt(k * piece,
                Bytes(std::string(piece, static_cast<char>('a' + k % 26))));
  for (std::size_t k = 0; k < pieces; ++k)
    ASSERT_EQ(Read(big, k * piece, piece),
              std::string(piece, static_cast<char>('a' + k % 26)));
  SpillFile moved = std::move(big);
  EXPECT_EQ(moved.size(), piece * pieces);
  EXPECT_EQ(Read(moved, 0, 1), "a");
  EXPECT_TRUE(std::filesystem::is_empty(dir_));
}

TEST_F(SpillFileTest, AMissingDirectoryIsAnErrorNamingIt) {
  try {
    SpillFile f(dir_ / "missing");
    ADD_FAILURE() << "a spill file in a missing directory";
  } catch (const std::system_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing"), std::string::npos);
  }
}

// Written once in pieces of any size, the artifact holds the bytes in order
// with the etag of the whole; the spill file is gone afterwards. A failing
// writer stores nothing.
TEST_F(SpillFileTest, PutSpilledStoresWhatWasWrittenWithItsEtag) {
  storage::Database db = storage::OpenAndMigrate((dir_ / "a.db").string());
  storage::JobRepository jobs(db);
  const storage::JobRecord job =
      jobs.Insert({.mode = "plan", .request_json = "{}"});
  storage::ArtifactRepository artifacts(db);
  std::string expected;
  for (int i = 0; i < 300'000; ++i) expected += static_cast<char>('a' + i % 7);
  const std::string etag =
      PutSpilled(artifacts, job.id, "big.txt", "text/plain", dir_,
                 [&](const SpillSink& sink) {
                   for (std::size_t at = 0; at < expected.size(); at += 4093)
                     sink(Bytes(expected.substr(at, 4093)));
                 });
  const auto stored = artifacts.Get(job.id, "big.txt");
  ASSERT_TRUE(stored);
  EXPECT_EQ(std::string(reinterpret_cast<const char*>(stored->data.data()),
                        stored->data.size()),
            expected);
  EXPECT_EQ(etag, storage::ContentEtag(Bytes(expected)));
  EXPECT_EQ(stored->etag, etag);
  // Copied from a file written at offsets, in small pieces.
  SpillFile out_of_order(dir_);
  out_of_order.WriteAt(5, Bytes("world"));
  out_of_order.WriteAt(0, Bytes("hello"));
  PutFromSpill(artifacts, job.id, "two.txt", "text/plain", out_of_order, 3);
  const auto two = artifacts.Get(job.id, "two.txt");
  ASSERT_TRUE(two);
  EXPECT_EQ(two->data.size(), 10u);
  EXPECT_EQ(std::memcmp(two->data.data(), "helloworld", 10), 0);
  EXPECT_THROW(PutSpilled(artifacts, job.id, "failed.txt", "text/plain", dir_,
                          [](const SpillSink&) {
                            throw std::runtime_error("the encoder failed");
                          }),
               std::runtime_error);
  EXPECT_FALSE(artifacts.Stat(job.id, "failed.txt"));
  // Only the database and its journal files are left in the directory.
  for (const auto& entry : std::filesystem::directory_iterator(dir_))
    EXPECT_EQ(entry.path().filename().string().rfind("a.db", 0), 0u)
        << entry.path();
}

TEST(SpillDirectoryFor, TheDatabasesDirectoryOrTheTemporaryOne) {
  EXPECT_EQ(SpillDirectoryFor("/var/lib/utcell/utcell.db"),
            std::filesystem::path("/var/lib/utcell"));
  EXPECT_EQ(SpillDirectoryFor("utcell.db"), std::filesystem::path("."));
  for (const char* memory : {"", ":memory:", "file:x?mode=memory"})
    EXPECT_EQ(SpillDirectoryFor(memory),
              std::filesystem::temp_directory_path());
}

}  // namespace
}  // namespace utcell::jobs
