#include "server/job_runner.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <random>
#include <thread>

#include "storage/database.h"
#include "storage/job_repository.h"

namespace utcell::server {
namespace {

// The tests' own pipeline: counts its points, checkpointing each, and can fail
// or wait for a stop.
class CountingPipeline : public jobs::Pipeline {
 public:
  ~CountingPipeline() override {
    if (locker.joinable()) locker.join();
  }
  std::atomic<int> runs{0};
  std::thread locker;
  void Run(jobs::JobContext& context) override {
    ++runs;
    const auto& r = context.request();
    if (r.value("fail", false))
      throw jobs::StageError("planning", "told to fail");
    if (r.value("throw", false)) throw std::runtime_error("unexpected");
    if (r.value("lock_after_ms", 0) > 0) {
      // Another connection takes the write lock as the job ends and holds it
      // past the busy timeout: recording the end must wait it out.
      auto other = std::make_shared<storage::Database>(context.db().filename());
      other->Execute("BEGIN EXCLUSIVE");
      locker = std::thread([other, ms = r.value("lock_after_ms", 0)] {
        std::this_thread::sleep_for(std::chrono::milliseconds(ms));
        other->Execute("COMMIT");
      });
      return;
    }
    if (r.value("full", false)) {
      context.SetState(storage::JobState::kScanning);
      throw storage::Error(13 /* SQLITE_FULL */, "database or disk is full",
                           "INSERT INTO scan_chunks ...");
    }
    int n = r.value("n", 1);
    int start =
        context.checkpoint() ? context.checkpoint()->value("next", 0) : 0;
    context.SetState(storage::JobState::kScanning);
    for (int i = start; i < n; ++i) {
      if (context.ShouldStop()) throw jobs::Stopped();
      std::this_thread::sleep_for(std::chrono::milliseconds(r.value("ms", 0)));
      storage::Transaction tx(context.db());
      context.SaveCheckpoint({{"next", i + 1}});
      tx.Commit();
      context.Progress(i + 1, n);
    }
  }
};

class JobRunnerTest : public ::testing::Test {
 protected:
  JobRunnerTest()
      : path_(std::filesystem::temp_directory_path() /
              ("runner-" + std::to_string(std::random_device()()) + ".db")),
        databases_(path_.string()) {}
  ~JobRunnerTest() override {
    for (const char* suffix : {"", "-wal", "-shm"}) {
      std::filesystem::remove(path_.string() + suffix);
    }
  }
  std::string Submit(const nlohmann::json& request) {
    storage::JobRepository jobs(databases_.ThisThread());
    return jobs.Insert({.mode = "count", .request_json = request.dump()}).id;
  }
  storage::JobRecord WaitEnd(const std::string& id) {
    storage::JobRepository jobs(databases_.ThisThread());
    for (int i = 0; i < 2000; ++i) {
      auto job = jobs.Get(id);
      if (storage::IsTerminal(job->state)) return *job;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return *jobs.Get(id);
  }

  std::filesystem::path path_;
  DatabaseProvider databases_;
  api::JobEvents events_;
  api::Metrics metrics_;
};

TEST_F(JobRunnerTest, RunsJobsInOrderAndRecordsTheOutcome) {
  JobRunner runner(databases_, events_, metrics_, 1);
  auto pipeline = std::make_unique<CountingPipeline>();
  auto* counting = pipeline.get();
  runner.Register("count", std::move(pipeline), true);
  std::string ok = Submit({{"n", 3}});
  std::string bad = Submit({{"fail", true}});
  std::string bug = Submit({{"throw", true}});
  runner.Start();
  runner.Wake();
  auto done = WaitEnd(ok);
  EXPECT_EQ(done.state, storage::JobState::kCompleted);
  EXPECT_EQ(done.points_done, 3);
  auto failed = WaitEnd(bad);
  EXPECT_EQ(failed.state, storage::JobState::kFailed);
  auto error = nlohmann::json::parse(*failed.error_json);
  EXPECT_EQ(error["stage"], "planning");
  EXPECT_EQ(error["detail"], "told to fail");
  auto crashed = WaitEnd(bug);
  EXPECT_EQ(crashed.state, storage::JobState::kFailed);
  EXPECT_EQ(nlohmann::json::parse(*crashed.error_json)["detail"], "unexpected");
  EXPECT_EQ(counting->runs.load(), 3);
  auto event = events_.Latest(ok, 0);
  ASSERT_TRUE(event);
  EXPECT_EQ(event->snapshot["state"], "completed");
  runner.Stop();
}

// A storage error escaping a pipeline fails the job in the stage it was in,
// with a reason a client can branch on.
TEST_F(JobRunnerTest, AFullDatabaseFailsTheJobInItsStageWithTheReason) {
  JobRunner runner(databases_, events_, metrics_, 1);
  runner.Register("count", std::make_unique<CountingPipeline>(), true);
  std::string id = Submit({{"full", true}});
  runner.Start();
  auto job = WaitEnd(id);
  EXPECT_EQ(job.state, storage::JobState::kFailed);
  auto error = nlohmann::json::parse(*job.error_json);
  EXPECT_EQ(error["stage"], "scanning");
  EXPECT_EQ(error["reason"], "database_full");
  EXPECT_NE(error["detail"].get<std::string>().find("--max-db-bytes"),
            std::string::npos)
      << error.dump();
  EXPECT_FALSE(error.contains("records_stored"));  // no scans row: no count
  runner.Stop();
}

// A lock held past SQLite's busy timeout (5 s) when the job ends: the first
// attempt to record the end fails with SQLITE_BUSY, the runner retries, and
// the job does not stay "scanning" until a restart.
TEST_F(JobRunnerTest, TheEndOfAJobIsRecordedAfterALockOutlastingTheTimeout) {
  JobRunner runner(databases_, events_, metrics_, 1);
  auto pipeline = std::make_unique<CountingPipeline>();
  auto* counting = pipeline.get();
  runner.Register("count", std::move(pipeline), true);
  std::string id = Submit({{"lock_after_ms", 7000}});
  const auto start = std::chrono::steady_clock::now();
  runner.Start();
  auto job = WaitEnd(id);
  while (!storage::IsTerminal(job.state) &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    job = WaitEnd(id);
  }
  EXPECT_EQ(job.state, storage::JobState::kCompleted);
  EXPECT_GE(std::chrono::steady_clock::now() - start,
            std::chrono::milliseconds(6900));
  // The runner publishes the end right after recording it; wait (bounded)
  // for that event rather than race it.
  auto event = events_.Latest(id, 0);
  while ((!event || event->snapshot["state"] != "completed") &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(40)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    event = events_.Latest(id, 0);
  }
  ASSERT_TRUE(event);
  EXPECT_EQ(event->snapshot["state"], "completed");
  runner.Stop();
  if (counting->locker.joinable()) counting->locker.join();
}

TEST_F(JobRunnerTest, UnknownModeFailsTheJob) {
  JobRunner runner(databases_, events_, metrics_, 1);
  storage::JobRepository jobs(databases_.ThisThread());
  std::string id = jobs.Insert({.mode = "nonesuch", .request_json = "{}"}).id;
  runner.Start();
  auto job = WaitEnd(id);
  EXPECT_EQ(job.state, storage::JobState::kFailed);
  EXPECT_NE(job.error_json->find("no pipeline"), std::string::npos);
}

TEST_F(JobRunnerTest, CancelStopsAtTheNextCheck) {
  JobRunner runner(databases_, events_, metrics_, 1);
  runner.Register("count", std::make_unique<CountingPipeline>(), true);
  std::string id = Submit({{"n", 100000}, {"ms", 1}});
  runner.Start();
  storage::JobRepository jobs(databases_.ThisThread());
  while (jobs.Get(id)->points_done < 3)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  EXPECT_EQ(jobs.RequestCancel(id), storage::CancelResult::kRequested);
  auto job = WaitEnd(id);
  EXPECT_EQ(job.state, storage::JobState::kCancelled);
  EXPECT_LT(job.points_done, 100000);
}

TEST_F(JobRunnerTest, StopLeavesResumableJobsToRecoverAndResume) {
  std::string id = Submit({{"n", 200}, {"ms", 1}});
  {
    JobRunner runner(databases_, events_, metrics_, 1);
    runner.Register("count", std::make_unique<CountingPipeline>(), true);
    runner.Start();
    storage::JobRepository jobs(databases_.ThisThread());
    while (jobs.Get(id)->points_done < 5)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    runner.Stop();
    EXPECT_FALSE(storage::IsTerminal(jobs.Get(id)->state));
  }
  JobRunner runner(databases_, events_, metrics_, 1);
  auto pipeline = std::make_unique<CountingPipeline>();
  runner.Register("count", std::move(pipeline), true);
  EXPECT_NE(runner.Recover().find("1 resumed"), std::string::npos);
  runner.Start();
  auto job = WaitEnd(id);
  EXPECT_EQ(job.state, storage::JobState::kCompleted);
  EXPECT_EQ(job.points_done, 200);
}

TEST_F(JobRunnerTest, NonResumableInterruptedJobFailsWithReason) {
  std::string id = Submit({{"n", 100000}, {"ms", 1}});
  {
    JobRunner runner(databases_, events_, metrics_, 1);
    runner.Register("count", std::make_unique<CountingPipeline>(), false);
    runner.Start();
    storage::JobRepository jobs(databases_.ThisThread());
    while (jobs.Get(id)->points_done < 2)
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    runner.Stop();
  }
  storage::JobRepository jobs(databases_.ThisThread());
  auto job = jobs.Get(id);
  EXPECT_EQ(job->state, storage::JobState::kFailed);
  EXPECT_NE(job->error_json->find("interrupted"), std::string::npos);
}

TEST_F(JobRunnerTest, TwoWorkersShareTheQueueWithoutDoubleRuns) {
  JobRunner runner(databases_, events_, metrics_, 2);
  auto pipeline = std::make_unique<CountingPipeline>();
  auto* counting = pipeline.get();
  runner.Register("count", std::move(pipeline), true);
  std::vector<std::string> ids;
  for (int i = 0; i < 20; ++i) ids.push_back(Submit({{"n", 2}}));
  runner.Start();
  for (const auto& id : ids)
    EXPECT_EQ(WaitEnd(id).state, storage::JobState::kCompleted);
  EXPECT_EQ(counting->runs.load(), 20);
}

}  // namespace
}  // namespace utcell::server
