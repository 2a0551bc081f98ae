#include "storage/job_repository.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "storage/artifact_repository.h"
#include "storage/ids.h"
#include "storage/migrations.h"
#include "storage/part_repository.h"
#include "tests/storage/fake_clock.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using std::chrono::milliseconds;
using testing::FakeClock;
using testing::TempDir;

class JobRepositoryTest : public ::testing::Test {
 protected:
  JobRepositoryTest()
      : db_(OpenAndMigrate(":memory:")), jobs_(db_, clock_.clock()) {}

  JobRecord Add(std::string mode = "through_transmission") {
    clock_.Advance(milliseconds(1));
    return jobs_.Insert({.mode = std::move(mode), .request_json = "{}"});
  }

  FakeClock clock_;
  Database db_;
  JobRepository jobs_;
};

TEST(JobStateTest, NamesRoundTrip) {
  for (JobState s :
       {JobState::kQueued, JobState::kPlanning, JobState::kScanning,
        JobState::kImaging, JobState::kCompleted, JobState::kFailed,
        JobState::kCancelled}) {
    EXPECT_EQ(ParseJobState(ToString(s)), s);
  }
  EXPECT_EQ(ToString(JobState::kImaging), "imaging");
  EXPECT_EQ(ParseJobState("Queued"), std::nullopt);
  EXPECT_EQ(ParseJobState(""), std::nullopt);
  EXPECT_TRUE(IsTerminal(JobState::kCompleted));
  EXPECT_TRUE(IsTerminal(JobState::kFailed));
  EXPECT_TRUE(IsTerminal(JobState::kCancelled));
  EXPECT_FALSE(IsTerminal(JobState::kQueued));
  EXPECT_FALSE(IsTerminal(JobState::kScanning));
}

TEST_F(JobRepositoryTest, InsertGeneratesAnIdAndQueues) {
  JobRecord job = jobs_.Insert({.mode = "plan",
                                .request_json = R"({"mode":"plan"})",
                                .points_total = 120});
  EXPECT_EQ(job.id.size(), 16u);
  EXPECT_EQ(job.mode, "plan");
  EXPECT_EQ(job.state, JobState::kQueued);
  EXPECT_EQ(job.request_json, R"({"mode":"plan"})");
  EXPECT_EQ(job.part_id, std::nullopt);
  EXPECT_EQ(job.points_done, 0);
  EXPECT_EQ(job.points_total, 120);
  EXPECT_EQ(job.progress_fraction, 0.0);
  EXPECT_FALSE(job.cancel_requested);
  EXPECT_EQ(job.created_at, "2024-05-01T12:00:00.000Z");
  EXPECT_EQ(job.started_at, std::nullopt);
  EXPECT_EQ(job.finished_at, std::nullopt);
  std::optional<JobRecord> got = jobs_.Get(job.id);
  ASSERT_TRUE(got);
  EXPECT_EQ(got->seq, job.seq);
  EXPECT_EQ(got->request_json, job.request_json);
  EXPECT_EQ(got->created_at, job.created_at);
  EXPECT_EQ(jobs_.Get("0000000000000000"), std::nullopt);
}

TEST_F(JobRepositoryTest, InsertAcceptsAGivenIdAndRefusesADuplicate) {
  JobRecord job =
      jobs_.Insert({.id = "my-id", .mode = "plan", .request_json = "{}"});
  EXPECT_EQ(job.id, "my-id");
  try {
    jobs_.Insert({.id = "my-id", .mode = "plan", .request_json = "{}"});
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_TRUE(e.is_constraint());
  }
}

TEST_F(JobRepositoryTest, InsertRefusesAnUnknownPart) {
  try {
    jobs_.Insert({.mode = "plan", .request_json = "{}", .part_id = "nope"});
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_TRUE(e.is_constraint());
  }
  PartRepository parts(db_, clock_.clock());
  PartRecord part =
      parts.Insert({.name = "p", .shape_type = "plate", .spec_json = "{}"});
  JobRecord job =
      jobs_.Insert({.mode = "plan", .request_json = "{}", .part_id = part.id});
  EXPECT_EQ(job.part_id, part.id);
}

TEST_F(JobRepositoryTest, ListPagesNewestFirstWithCursor) {
  std::vector<std::string> ids;
  for (int i = 0; i < 7; ++i) ids.push_back(Add().id);
  std::vector<std::string> seen;
  std::optional<std::string> cursor;
  std::vector<std::size_t> sizes;
  do {
    JobPage page = jobs_.List(std::nullopt, 3, cursor);
    sizes.push_back(page.items.size());
    for (const JobRecord& j : page.items) seen.push_back(j.id);
    cursor = page.next_cursor;
  } while (cursor);
  EXPECT_EQ(sizes, (std::vector<std::size_t>{3, 3, 1}));
  std::reverse(ids.begin(), ids.end());
  EXPECT_EQ(seen, ids);
}

TEST_F(JobRepositoryTest, ListOfExactlyLimitHasNoNextCursor) {
  Add();
  Add();
  JobPage page = jobs_.List(std::nullopt, 2);
  EXPECT_EQ(page.items.size(), 2u);
  EXPECT_EQ(page.next_cursor, std::nullopt);
  EXPECT_TRUE(jobs_.List(JobState::kFailed, 10).items.empty());
}

TEST_F(JobRepositoryTest, ListFiltersByStateAcrossPages) {
  std::vector<std::string> queued;
  for (int i = 0; i < 6; ++i) {
    JobRecord j = Add();
    if (i % 2 == 0) {
      jobs_.SetState(j.id, JobState::kCompleted);
    } else {
      queued.push_back(j.id);
    }
  }
  JobPage first = jobs_.List(JobState::kQueued, 2);
  ASSERT_EQ(first.items.size(), 2u);
  ASSERT_TRUE(first.next_cursor);
  JobPage second = jobs_.List(JobState::kQueued, 2, first.next_cursor);
  ASSERT_EQ(second.items.size(), 1u);
  EXPECT_EQ(second.next_cursor, std::nullopt);
  EXPECT_EQ(first.items[0].id, queued[2]);
  EXPECT_EQ(first.items[1].id, queued[1]);
  EXPECT_EQ(second.items[0].id, queued[0]);
  for (const JobRecord& j : jobs_.List(JobState::kCompleted, 10).items) {
    EXPECT_EQ(j.state, JobState::kCompleted);
  }
}

TEST_F(JobRepositoryTest, ListRejectsBadLimitsAndCursors) {
  EXPECT_THROW(jobs_.List(std::nullopt, 0), std::invalid_argument);
  EXPECT_THROW(jobs_.List(std::nullopt, 1001), std::invalid_argument);
  EXPECT_THROW(jobs_.List(std::nullopt, 10, std::string("garbage")),
               std::invalid_argument);
  EXPECT_NO_THROW(jobs_.List(std::nullopt, 1000, EncodeCursor(5)));
}

TEST_F(JobRepositoryTest, CountsByState) {
  for (int i = 0; i < 5; ++i) Add();
  jobs_.ClaimNext();
  JobRecord done = *jobs_.ClaimNext();
  jobs_.SetState(done.id, JobState::kCompleted);
  std::map<JobState, std::int64_t> counts = jobs_.CountByState();
  EXPECT_EQ(counts.size(), 7u);
  EXPECT_EQ(counts[JobState::kQueued], 3);
  EXPECT_EQ(counts[JobState::kPlanning], 1);
  EXPECT_EQ(counts[JobState::kCompleted], 1);
  EXPECT_EQ(counts[JobState::kFailed], 0);
  EXPECT_EQ(jobs_.CountQueued(), 3);
}

TEST_F(JobRepositoryTest, ClaimTakesTheOldestQueuedJobFirst) {
  std::vector<std::string> ids;
  for (int i = 0; i < 4; ++i) ids.push_back(Add().id);
  jobs_.RequestCancel(ids[1]);  // a cancelled job is skipped
  clock_.Advance(milliseconds(500));
  std::optional<JobRecord> a = jobs_.ClaimNext();
  ASSERT_TRUE(a);
  EXPECT_EQ(a->id, ids[0]);
  EXPECT_EQ(a->state, JobState::kPlanning);
  EXPECT_EQ(a->started_at, "2024-05-01T12:00:00.504Z");
  EXPECT_EQ(jobs_.Get(ids[0])->state, JobState::kPlanning);
  EXPECT_EQ(jobs_.ClaimNext()->id, ids[2]);
  EXPECT_EQ(jobs_.ClaimNext()->id, ids[3]);
  EXPECT_EQ(jobs_.ClaimNext(), std::nullopt);
}

TEST(JobRepositoryClaimTest, ClaimIsAtomicAcrossTwoConnections) {
  TempDir dir;
  const std::string path = dir.File("claim.db");
  constexpr int kJobs = 200;
  {
    Database db = OpenAndMigrate(path);
    JobRepository jobs(db);
    Transaction tx(db);
    for (int i = 0; i < kJobs; ++i)
      jobs.Insert({.mode = "plan", .request_json = "{}"});
    tx.Commit();
  }
  std::vector<std::string> claimed[2];
  std::atomic<int> failures{0};
  auto worker = [&](int who) {
    try {
      Database db(path);
      JobRepository jobs(db);
      while (std::optional<JobRecord> job = jobs.ClaimNext()) {
        claimed[who].push_back(job->id);
      }
    } catch (const Error&) {
      ++failures;
    }
  };
  std::thread t0(worker, 0);
  std::thread t1(worker, 1);
  t0.join();
  t1.join();
  EXPECT_EQ(failures.load(), 0);
  std::set<std::string> all(claimed[0].begin(), claimed[0].end());
  all.insert(claimed[1].begin(), claimed[1].end());
  EXPECT_EQ(claimed[0].size() + claimed[1].size(),
            static_cast<std::size_t>(kJobs));
  EXPECT_EQ(all.size(), static_cast<std::size_t>(kJobs));  // no job twice
  Database db(path);
  EXPECT_EQ(JobRepository(db).CountByState()[JobState::kPlanning], kJobs);
}

TEST_F(JobRepositoryTest, UpdatesProgress) {
  JobRecord job = Add();
  EXPECT_TRUE(jobs_.UpdateProgress(job.id, 25, 100, 0.25));
  JobRecord got = *jobs_.Get(job.id);
  EXPECT_EQ(got.points_done, 25);
  EXPECT_EQ(got.points_total, 100);
  EXPECT_DOUBLE_EQ(got.progress_fraction, 0.25);
  EXPECT_FALSE(jobs_.UpdateProgress("missing", 1, 2, 0.5));
}

TEST_F(JobRepositoryTest, SetStateStampsTerminalStatesAndFreezesThem) {
  JobRecord job = Add();
  ASSERT_TRUE(jobs_.ClaimNext());
  EXPECT_TRUE(jobs_.SetState(job.id, JobState::kScanning));
  EXPECT_EQ(jobs_.Get(job.id)->finished_at, std::nullopt);
  clock_.Advance(milliseconds(2000));
  const std::string error = R"({"title":"infeasible"})";
  EXPECT_TRUE(jobs_.SetState(job.id, JobState::kFailed, error));
  JobRecord got = *jobs_.Get(job.id);
  EXPECT_EQ(got.state, JobState::kFailed);
  EXPECT_EQ(got.error_json, error);
  EXPECT_EQ(got.finished_at, "2024-05-01T12:00:02.001Z");
  // Terminal is final.
  EXPECT_FALSE(jobs_.SetState(job.id, JobState::kCompleted));
  EXPECT_EQ(jobs_.Get(job.id)->state, JobState::kFailed);
  EXPECT_FALSE(jobs_.SetState("missing", JobState::kImaging));
}

TEST_F(JobRepositoryTest, SetStateWithoutErrorKeepsTheError) {
  JobRecord job = Add();
  jobs_.SetState(job.id, JobState::kImaging, R"({"title":"warning"})");
  jobs_.SetState(job.id, JobState::kCompleted);
  EXPECT_EQ(jobs_.Get(job.id)->error_json, R"({"title":"warning"})");
}

TEST_F(JobRepositoryTest, CancelSemantics) {
  JobRecord queued = Add();
  JobRecord running = Add();
  JobRecord finished = Add();
  ASSERT_EQ(jobs_.ClaimNext()->id, queued.id);  // claims the oldest...
  // ...so use the others to get one of each state.
  jobs_.SetState(queued.id, JobState::kCompleted);
  jobs_.SetState(finished.id, JobState::kCancelled);
  ASSERT_EQ(jobs_.ClaimNext()->id, running.id);
  JobRecord waiting = Add();

  EXPECT_EQ(jobs_.RequestCancel(waiting.id), CancelResult::kCancelled);
  JobRecord w = *jobs_.Get(waiting.id);
  EXPECT_EQ(w.state, JobState::kCancelled);
  EXPECT_TRUE(w.finished_at);
  EXPECT_TRUE(jobs_.IsCancelRequested(waiting.id));

  EXPECT_FALSE(jobs_.IsCancelRequested(running.id));
  EXPECT_EQ(jobs_.RequestCancel(running.id), CancelResult::kRequested);
  EXPECT_TRUE(jobs_.IsCancelRequested(running.id));
  EXPECT_EQ(jobs_.Get(running.id)->state,
            JobState::kPlanning);  // runner stops it
  EXPECT_EQ(jobs_.RequestCancel(running.id), CancelResult::kAlreadyRequested);

  EXPECT_EQ(jobs_.RequestCancel(queued.id), CancelResult::kNotCancellable);
  EXPECT_FALSE(jobs_.IsCancelRequested(queued.id));
  EXPECT_EQ(jobs_.RequestCancel(finished.id), CancelResult::kNotCancellable);
  EXPECT_EQ(jobs_.RequestCancel("missing"), CancelResult::kNotFound);
  EXPECT_FALSE(jobs_.IsCancelRequested("missing"));
}

TEST_F(JobRepositoryTest,
       CheckpointCommitsOrRollsBackWithTheCallersTransaction) {
  JobRecord job = Add();
  {
    Transaction tx(db_);
    EXPECT_TRUE(jobs_.SaveCheckpoint(job.id, R"({"next_point":10})"));
    jobs_.UpdateProgress(job.id, 10, 100, 0.1);
    tx.Commit();
  }
  {
    Transaction tx(db_);
    jobs_.SaveCheckpoint(job.id, R"({"next_point":20})");
    jobs_.UpdateProgress(job.id, 20, 100, 0.2);
  }  // e.g. the chunk insert failed: neither survives
  JobRecord got = *jobs_.Get(job.id);
  EXPECT_EQ(got.checkpoint_json, R"({"next_point":10})");
  EXPECT_EQ(got.points_done, 10);
  EXPECT_FALSE(jobs_.SaveCheckpoint("missing", "{}"));
}

TEST_F(JobRepositoryTest, RecoverInterruptedRequeuesResumableAndFailsTheRest) {
  JobRecord untouched_queued = Add();
  JobRecord done = Add();
  JobRecord resumable = Add("through_transmission");
  JobRecord no_checkpoint = Add("through_transmission");
  JobRecord not_resumable = Add("plan");
  JobRecord cancelling = Add("through_transmission");
  jobs_.SetState(done.id, JobState::kCompleted);
  jobs_.SetState(resumable.id, JobState::kScanning);
  jobs_.SaveCheckpoint(resumable.id, R"({"next_point":42})");
  jobs_.SetState(no_checkpoint.id, JobState::kPlanning);
  jobs_.SetState(not_resumable.id, JobState::kImaging);
  jobs_.SaveCheckpoint(not_resumable.id, "{}");
  jobs_.SetState(cancelling.id, JobState::kScanning);
  jobs_.SaveCheckpoint(cancelling.id, "{}");
  jobs_.RequestCancel(cancelling.id);

  std::vector<std::string> asked;
  RecoveryReport report = jobs_.RecoverInterrupted([&](std::string_view mode) {
    asked.emplace_back(mode);
    return mode == "through_transmission";
  });
  // A resumable job without a checkpoint had committed nothing: it starts
  // again.
  EXPECT_EQ(report.requeued,
            (std::vector<std::string>{resumable.id, no_checkpoint.id}));
  EXPECT_EQ(report.failed, std::vector<std::string>{not_resumable.id});
  EXPECT_EQ(report.cancelled, std::vector<std::string>{cancelling.id});

  JobRecord r = *jobs_.Get(resumable.id);
  EXPECT_EQ(r.state, JobState::kQueued);
  EXPECT_EQ(r.checkpoint_json, R"({"next_point":42})");
  EXPECT_EQ(r.finished_at, std::nullopt);

  for (const std::string& id : report.failed) {
    JobRecord f = *jobs_.Get(id);
    EXPECT_EQ(f.state, JobState::kFailed);
    EXPECT_TRUE(f.finished_at);
    ASSERT_TRUE(f.error_json);
    nlohmann::json error = nlohmann::json::parse(*f.error_json);
    EXPECT_EQ(error["title"], "interrupted");
    EXPECT_TRUE(error["detail"].is_string());
  }
  EXPECT_EQ(
      nlohmann::json::parse(*jobs_.Get(not_resumable.id)->error_json)["state"],
      "imaging");
  EXPECT_EQ(jobs_.Get(no_checkpoint.id)->state, JobState::kQueued);
  EXPECT_EQ(jobs_.Get(no_checkpoint.id)->checkpoint_json, std::nullopt);
  EXPECT_EQ(jobs_.Get(cancelling.id)->state, JobState::kCancelled);
  EXPECT_EQ(jobs_.Get(untouched_queued.id)->state, JobState::kQueued);
  EXPECT_EQ(jobs_.Get(done.id)->state, JobState::kCompleted);

  // The requeued jobs are claimed after the older queued one.
  EXPECT_EQ(jobs_.ClaimNext()->id, untouched_queued.id);
  EXPECT_EQ(jobs_.ClaimNext()->id, resumable.id);
  EXPECT_EQ(jobs_.ClaimNext()->id, no_checkpoint.id);
  // Without a predicate nothing is resumable: the three just claimed fail.
  RecoveryReport again = jobs_.RecoverInterrupted(nullptr);
  EXPECT_EQ(again.failed.size(), 3u);
  EXPECT_TRUE(again.requeued.empty());
}

TEST_F(JobRepositoryTest, DeleteCascadesToArtifacts) {
  JobRecord job = Add();
  JobRecord other = Add();
  ArtifactRepository artifacts(db_, clock_.clock());
  artifacts.Put(job.id, "report.json", "application/json", "{}");
  artifacts.Put(job.id, "cscan.png", "image/png", "PNG");
  artifacts.Put(other.id, "report.json", "application/json", "{}");
  EXPECT_TRUE(jobs_.Delete(job.id));
  EXPECT_EQ(jobs_.Get(job.id), std::nullopt);
  EXPECT_TRUE(artifacts.List(job.id).empty());
  EXPECT_EQ(artifacts.List(other.id).size(), 1u);
  EXPECT_FALSE(jobs_.Delete(job.id));
}

}  // namespace
}  // namespace utcell::storage
