#include "storage/program_repository.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "tests/storage/fake_clock.h"

namespace utcell::storage {
namespace {

using std::chrono::milliseconds;
using testing::FakeClock;

class ProgramRepositoryTest : public ::testing::Test {
 protected:
  ProgramRepositoryTest()
      : db_(OpenAndMigrate(":memory:")),
        programs_(db_, clock_.clock()),
        jobs_(db_, clock_.clock()) {}

  ProgramRecord Add(std::string name, std::size_t bytes = 5) {
    clock_.Advance(milliseconds(1));
    std::vector<std::byte> zip(bytes, std::byte{0});
    if (!zip.empty()) zip[0] = std::byte{'P'};
    return programs_.Insert({.name = std::move(name),
                             .checksum = "xxh3:0123456789abcdef",
                             .summary_json = R"({"robots":{}})",
                             .zip = std::move(zip)});
  }

  FakeClock clock_;
  Database db_;
  ProgramRepository programs_;
  JobRepository jobs_;
};

TEST_F(ProgramRepositoryTest, InsertGetWithAndWithoutTheZip) {
  const ProgramRecord p = Add("tube", 7);
  EXPECT_EQ(p.id.size(), 16u);
  EXPECT_EQ(p.name, "tube");
  EXPECT_EQ(p.zip_bytes, 7);
  EXPECT_EQ(p.created_at, "2024-05-01T12:00:00.001Z");
  const auto without = programs_.Get(p.id, /*with_zip=*/false);
  ASSERT_TRUE(without);
  EXPECT_EQ(without->zip, std::nullopt);
  EXPECT_EQ(without->summary_json, R"({"robots":{}})");
  EXPECT_EQ(without->checksum, "xxh3:0123456789abcdef");
  const auto with = programs_.Get(p.id);
  ASSERT_TRUE(with && with->zip);
  ASSERT_EQ(with->zip->size(), 7u);
  EXPECT_EQ((*with->zip)[0], std::byte{'P'});
  EXPECT_EQ((*with->zip)[6], std::byte{0});
  EXPECT_EQ(programs_.Get("missing"), std::nullopt);
}

TEST_F(ProgramRepositoryTest, ListsNewestFirstInPages) {
  const ProgramRecord a = Add("a");
  const ProgramRecord b = Add("b");
  const ProgramRecord c = Add("c");
  const ProgramPage first = programs_.List(2);
  ASSERT_EQ(first.items.size(), 2u);
  EXPECT_EQ(first.items[0].id, c.id);
  EXPECT_EQ(first.items[1].id, b.id);
  EXPECT_EQ(first.items[0].zip, std::nullopt);
  ASSERT_TRUE(first.next_cursor);
  const ProgramPage second = programs_.List(2, first.next_cursor);
  ASSERT_EQ(second.items.size(), 1u);
  EXPECT_EQ(second.items[0].id, a.id);
  EXPECT_FALSE(second.next_cursor);
}

TEST_F(ProgramRepositoryTest, DeleteRefusedWhileAQueuedOrRunningJobUsesIt) {
  const ProgramRecord p = Add("p");
  const ProgramRecord other = Add("other");
  const JobRecord job = jobs_.Insert(
      {.mode = "through_transmission",
       .request_json =
           R"({"motion":{"type":"val3","program_id":")" + p.id + R"("}})"});
  jobs_.Insert({.mode = "plan", .request_json = "not json"});
  EXPECT_EQ(programs_.Delete(p.id), ProgramDeleteResult::kInUse);
  ASSERT_TRUE(jobs_.ClaimNext());
  EXPECT_EQ(programs_.Delete(p.id), ProgramDeleteResult::kInUse);
  jobs_.SetState(job.id, JobState::kCompleted);
  EXPECT_EQ(programs_.Delete(other.id), ProgramDeleteResult::kDeleted);
  EXPECT_EQ(programs_.Delete(p.id), ProgramDeleteResult::kDeleted);
  EXPECT_EQ(programs_.Get(p.id), std::nullopt);
  EXPECT_EQ(programs_.Delete(p.id), ProgramDeleteResult::kNotFound);
}

}  // namespace
}  // namespace utcell::storage
