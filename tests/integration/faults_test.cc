// Faults during scan jobs on the real server: kill -9 at seeded random moments
// across queued and running scans, a database quota that a scan outgrows
// (SQLITE_FULL), and a database held under an exclusive lock by another
// process. After each: the SQLite file passes integrity_check, stored records
// are exact and contiguous, every job ends completed or failed with a reason,
// and the server keeps serving.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "database_checks.h"
#include "scan_requests.h"
#include "server_process.h"
#include "storage/database.h"

namespace utcell::testing {
namespace {

// Seed 000 §5.2's PMMA box (520 × 500 × 400, 12 mm walls) with one disc on
// the scanned x+ wall.
const char* kBox = R"json({
  "name": "PMMA box, faults", "material": "pmma",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12},
  "defects": [
    {"type": "disc", "surface": "x+", "center_mm": [230, 195], "diameter_mm": 5, "depth_mm": 0, "transmission": 0}
  ]})json";

/// A through-transmission scan of u ∈ [200, 300], v ∈ [190, 190 + v_extent]
/// on x+ at 0.5 mm pitch: (2 v_extent + 1) lines of 201 records. At 500 mm/s
/// on the realtime clock it triggers at 1 kHz.
nlohmann::json ScanJob(const std::string& part_id, double v_extent,
                       const std::string& clock, double speed = 500) {
  return RasterScanJob(part_id, 200, 300, 190, 190 + v_extent, 0.5, speed,
                       clock);
}

/// A small plan job (coarse pitch) on the same wall.
nlohmann::json PlanJob(const std::string& part_id) {
  nlohmann::json j = ScanJob(part_id, 20, "fast");
  j["mode"] = "plan";
  j["scan"]["step_pitch_mm"] = 5;
  j["scan"]["sampling_pitch_mm"] = 5;
  j.erase("emulation");
  j.erase("ultrasound");
  return j;
}

bool IsRunning(const nlohmann::json& job) {
  const std::string s = job.value("state", "");
  return s == "planning" || s == "scanning" || s == "imaging";
}

std::string Detail(const nlohmann::json& job) {
  const nlohmann::json& e = job["error"];
  if (e.is_object()) return e.value("detail", "");
  return e.is_string() ? e.get<std::string>() : "";
}

/// The jobs of `ids` as the server reports them.
std::map<std::string, nlohmann::json> Jobs(
    HttpClient& client, const std::vector<std::string>& ids) {
  std::map<std::string, nlohmann::json> out;
  for (const auto& id : ids) out[id] = client.Get("/api/v1/jobs/" + id).Json();
  return out;
}

/// The job that runs now, if any.
std::optional<std::pair<std::string, nlohmann::json>> Running(
    HttpClient& client, const std::vector<std::string>& ids) {
  for (auto& [id, job] : Jobs(client, ids))
    if (IsRunning(job)) return std::pair{id, job};
  return std::nullopt;
}

enum class KillAt {
  kAfterSubmission,  // a few ms after a new job's 202
  kPlanning,         // as soon as a job is seen planning
  kScanning,         // at a random number of records into a scan
  kBetweenChunks,    // right after a chunk's commit became visible
  kRandomDelay,      // a random delay after the start (start-up, recovery)
};

const char* Name(KillAt k) {
  switch (k) {
    case KillAt::kAfterSubmission:
      return "after-submission";
    case KillAt::kPlanning:
      return "planning";
    case KillAt::kScanning:
      return "scanning";
    case KillAt::kBetweenChunks:
      return "between-chunks";
    case KillAt::kRandomDelay:
      return "random-delay";
  }
  return "?";
}

// kill -9 at each moment of `plan` (the first entry stays first, the others
// are shuffled with `seed`), restarting the server after each, with two or
// more scan jobs queued at every kill; then every job must complete exactly.
void KillAtSeededMoments(std::vector<KillAt> plan, std::uint32_t seed) {
  TempDir dir;
  const auto db = dir.path() / "faults.db";
  // 100 × 5 mm: 11 lines of 201 records, about 2.2 s at 1 kHz; chunks of
  // 1024 records, so about one commit a second.
  const std::int64_t per_job = 11 * 201;
  std::vector<std::string> ids;
  std::map<std::string, std::int64_t> estimate_points;
  std::string part_id;
  auto submit = [&](HttpClient& client) {
    auto r = client.Post("/api/v1/jobs", ScanJob(part_id, 5, "realtime"));
    EXPECT_EQ(r.status, 202) << r.body;
    const std::string id = r.Json()["id"];
    estimate_points[id] = r.Json()["estimate"]["points"];
    EXPECT_EQ(estimate_points[id], per_job);
    ids.push_back(id);
  };
  {
    ServerProcess server(db);
    HttpClient client(server.port());
    auto part = client.Request("POST", "/api/v1/parts", kBox);
    ASSERT_EQ(part.status, 201) << part.body;
    part_id = part.Json()["id"];
    submit(client);
    submit(client);
    server.Kill();  // before the first job got far (or even started)
  }
  ASSERT_EQ(Integrity(db), "ok");

  std::mt19937 rng(seed);
  // The submission early, so the third job is in the queue for most kills.
  std::shuffle(plan.begin() + 1, plan.end(), rng);
  if (plan.size() > 2) std::swap(plan[0], plan[1]);
  const auto deadline = std::chrono::seconds(15);
  for (std::size_t k = 0; k < plan.size(); ++k) {
    ServerProcess server(db);
    HttpClient client(server.port());
    // Two jobs in the queue at least (one running, one waiting), so every
    // kill finds work to interrupt.
    int open = 0;
    for (auto& [id, job] : Jobs(client, ids)) open += IsTerminal(job) ? 0 : 1;
    if (open < 2 || plan[k] == KillAt::kAfterSubmission) submit(client);
    std::string observed = "-";
    const auto end = std::chrono::steady_clock::now() + deadline;
    switch (plan[k]) {
      case KillAt::kAfterSubmission:
        std::this_thread::sleep_for(std::chrono::milliseconds(
            std::uniform_int_distribution<int>(0, 20)(rng)));
        observed = "submitted";
        break;
      case KillAt::kPlanning:
        while (std::chrono::steady_clock::now() < end) {
          if (auto r = Running(client, ids)) {
            observed = r->second["state"];
            break;
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
        break;
      case KillAt::kScanning: {
        const std::int64_t extra =
            std::uniform_int_distribution<std::int64_t>(50, 2500)(rng);
        // Progress moves by chunks: the kill comes at the first commit at
        // or past the target, or when the job leaves scanning.
        std::optional<std::pair<std::string, std::int64_t>> target;
        while (std::chrono::steady_clock::now() < end) {
          auto r = Running(client, ids);
          if (!r) continue;
          const std::int64_t done = r->second["progress"]["points_done"];
          if (target &&
              (r->first != target->first || r->second["state"] != "scanning")) {
            observed = "as a scan ended: " + r->second["state"].dump();
            break;
          }
          if (r->second["state"] == "scanning") {
            if (!target) target = std::pair{r->first, done + extra};
            if (done >= target->second) {
              observed = "scanning at " + std::to_string(done);
              break;
            }
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(5));
        }
        break;
      }
      case KillAt::kBetweenChunks: {
        std::optional<std::pair<std::string, std::int64_t>> first;
        while (std::chrono::steady_clock::now() < end) {
          auto r = Running(client, ids);
          if (r && r->second["state"] == "scanning") {
            const std::int64_t done = r->second["progress"]["points_done"];
            if (!first || first->first != r->first) {
              first = std::pair{r->first, done};
            } else if (done != first->second) {
              observed = "after the commit of record " + std::to_string(done);
              break;
            }
          }
          std::this_thread::sleep_for(std::chrono::milliseconds(2));
        }
        break;
      }
      case KillAt::kRandomDelay:
        std::this_thread::sleep_for(std::chrono::milliseconds(
            std::uniform_int_distribution<int>(0, 3000)(rng)));
        observed = "random delay";
        break;
    }
    if (observed == "-") {
      for (auto& [id, job] : Jobs(client, ids))
        std::cout << "  (no moment seen) " << id << " " << job["state"] << " "
                  << job["progress"]["points_done"] << "\n";
    }
    server.Kill();
    std::cout << "[ kill " << k + 1 << " ] " << Name(plan[k]) << ": "
              << observed << "\n";
    ASSERT_EQ(Integrity(db), "ok") << "after kill " << k + 1;
    for (const auto& id : ids) {
      const StoredRecords s = ReadStored(db, id);
      EXPECT_TRUE(s.contiguous) << id << " after kill " << k + 1;
      if (s.scans_row >= 0) {
        EXPECT_EQ(s.records, s.scans_row) << id;
      }
      EXPECT_LE(s.records, per_job) << id;
    }
  }

  ServerProcess server(db);
  HttpClient client(server.port());
  int completed = 0;
  for (const auto& id : ids) {
    auto job = WaitForJob(client, id, IsTerminal, std::chrono::seconds(120));
    const std::string state = job["state"];
    const StoredRecords s = ReadStored(db, id);
    EXPECT_TRUE(s.contiguous) << id;
    std::cout << "[ job ] " << id << " " << state << ", " << s.records
              << " records in " << s.chunks << " chunks\n";
    if (state == "completed") {
      ++completed;
      EXPECT_EQ(s.records, estimate_points[id]) << id;
      EXPECT_EQ(s.scans_row, estimate_points[id]) << id;
      EXPECT_EQ(job["progress"]["points_done"], estimate_points[id]) << id;
      EXPECT_EQ(job["progress"]["points_total"], estimate_points[id]) << id;
      // The last record is the planned raster's last point.
      auto last = client.Get("/api/v1/jobs/" + id + "/ascans/" +
                             std::to_string(per_job - 1));
      ASSERT_EQ(last.status, 200) << last.body.substr(0, 300);
      EXPECT_NEAR(last.Json()["v_mm"].get<double>(), 195.0, 0.01);
    } else {
      EXPECT_EQ(state, "failed") << job.dump();
      EXPECT_FALSE(Detail(job).empty()) << job.dump();
      if (s.scans_row >= 0) {
        EXPECT_EQ(s.records, s.scans_row) << id;
      }
    }
  }
  // Two submitted before the first kill, more whenever fewer than two were
  // open at a restart.
  EXPECT_GE(ids.size(), plan.size() >= 10 ? 3u : 2u);
  // Resuming is what the scan mode promises: a kill is not a reason to fail.
  EXPECT_EQ(completed, static_cast<int>(ids.size())) << server.Log();
  EXPECT_EQ(Integrity(db), "ok");
}

// 33–41 s in release. Under AddressSanitizer every restart re-plans the
// raster at a tenth of the speed (about 196 s in all), so the sanitizer build
// runs the two-kill variant below instead.
TEST(Faults, KillDashNineAtTenSeededMomentsAcrossQueuedScans) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "10 kills take about 196 s under AddressSanitizer (each "
                  "restart re-plans); the release preset runs this test and "
                  "KillDashNineAtTwoSeededMoments runs here";
#endif
  KillAtSeededMoments(
      {KillAt::kAfterSubmission, KillAt::kPlanning, KillAt::kPlanning,
       KillAt::kScanning, KillAt::kScanning, KillAt::kScanning,
       KillAt::kBetweenChunks, KillAt::kBetweenChunks, KillAt::kBetweenChunks,
       KillAt::kRandomDelay},
      20240611);
}

// The light variant for the sanitizer build: one kill mid-scan, one right
// after a chunk's commit (the ten-kill test covers both in release).
TEST(Faults, KillDashNineAtTwoSeededMoments) {
#if !defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP()
      << "release runs KillDashNineAtTenSeededMomentsAcrossQueuedScans";
#endif
  KillAtSeededMoments({KillAt::kScanning, KillAt::kBetweenChunks}, 7);
}

TEST(Faults, AScanBeyondTheDatabaseQuotaFailsCleanlyAndTheServerRecovers) {
  TempDir dir;
  const auto db = dir.path() / "quota.db";
  // One 4221-record scan takes about 9.6 MB with its samples stored raw
  // (2000 sample bytes + 260 record bytes each, plus B-tree pages); the quota
  // holds one, not two. (zstd would store them in about half: then the
  // submission-time check, which counts raw bytes, refuses the second before
  // it could outgrow the quota.)
  const std::string quota = std::to_string(16u << 20);
  ServerProcess server(db,
                       {"--max-db-bytes", quota, "--scan-compression", "none"});
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kBox);
  ASSERT_EQ(part.status, 201) << part.body;
  const std::string part_id = part.Json()["id"];
  auto plan = client.Post("/api/v1/jobs", PlanJob(part_id));
  ASSERT_EQ(plan.status, 202) << plan.body;
  const std::string plan_id = plan.Json()["id"];
  ASSERT_EQ(WaitForJob(client, plan_id, IsTerminal)["state"], "completed");
  const std::string part_before = client.Get("/api/v1/parts/" + part_id).body;
  const std::string plan_before = client.Get("/api/v1/jobs/" + plan_id).body;
  const std::string trajectory_before =
      client.Get("/api/v1/jobs/" + plan_id + "/trajectory").body;

  // Two scans, each within the quota alone: the first completes, the second
  // runs out of pages half-way.
  auto a = client.Post("/api/v1/jobs", ScanJob(part_id, 10, "fast"));
  ASSERT_EQ(a.status, 202) << a.body;
  auto b = client.Post("/api/v1/jobs", ScanJob(part_id, 10, "fast"));
  ASSERT_EQ(b.status, 202) << b.body;
  const std::string a_id = a.Json()["id"], b_id = b.Json()["id"];
  auto job_a = WaitForJob(client, a_id, IsTerminal, std::chrono::seconds(120));
  ASSERT_EQ(job_a["state"], "completed") << job_a.dump() << server.Log();
  auto job_b = WaitForJob(client, b_id, IsTerminal, std::chrono::seconds(120));
  ASSERT_EQ(job_b["state"], "failed") << job_b.dump();
  const std::string reason = Detail(job_b);
  EXPECT_NE(reason.find("full"), std::string::npos) << job_b.dump();
  EXPECT_EQ(job_b["error"]["stage"], "scanning") << job_b.dump();
  std::cout << "[ failed scan ] " << job_b["error"].dump() << "\n";

  EXPECT_EQ(Integrity(db), "ok");
  const StoredRecords sa = ReadStored(db, a_id);
  EXPECT_EQ(sa.records, 21 * 201);
  EXPECT_EQ(sa.scans_row, 21 * 201);
  EXPECT_TRUE(sa.contiguous);
  const StoredRecords sb = ReadStored(db, b_id);
  EXPECT_LT(sb.records, 21 * 201);
  EXPECT_EQ(sb.records, sb.scans_row);
  EXPECT_EQ(job_b["error"]["records_stored"], sb.records) << job_b.dump();
  EXPECT_TRUE(sb.contiguous);
  // The file and the scan files stay within the quota (the WAL beside the
  // file is not counted; each scan file may end a page past it).
  const storage::ScanFiles scan_files(db.string());
  EXPECT_TRUE(scan_files.Exists(a_id));
  EXPECT_TRUE(scan_files.Exists(b_id));
  EXPECT_LE(std::filesystem::file_size(db) + scan_files.TotalBytes(),
            (16u << 20) + 4096 + 2 * storage::kScanFilePageSize);

  // Earlier data intact, the server serving.
  EXPECT_EQ(client.Get("/healthz").status, 200);
  EXPECT_EQ(client.Get("/api/v1/parts/" + part_id).body, part_before);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + plan_id).body, plan_before);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + plan_id + "/trajectory").body,
            trajectory_before);
  EXPECT_EQ(client.Get("/api/v1/jobs/" + a_id + "/ascans/4220").status, 200);

  // Deleting the failed job frees its pages; a small job then completes.
  ASSERT_EQ(client.Request("DELETE", "/api/v1/jobs/" + b_id).status, 204);
  EXPECT_FALSE(scan_files.Exists(b_id));
  EXPECT_EQ(ReadStored(db, b_id).records, 0);
  auto again = client.Post("/api/v1/jobs", PlanJob(part_id));
  ASSERT_EQ(again.status, 202) << again.body;
  auto job = WaitForJob(client, again.Json()["id"], IsTerminal);
  EXPECT_EQ(job["state"], "completed") << job.dump();
  EXPECT_EQ(Integrity(db), "ok");
}

TEST(Faults, AScanThatExceedsTheQuotaIsRefusedAtSubmissionWith507) {
  TempDir dir;
  const auto db = dir.path() / "quota507.db";
  ServerProcess server(db, {"--max-db-bytes", std::to_string(8u << 20)});
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kBox);
  ASSERT_EQ(part.status, 201) << part.body;
  const std::string part_id = part.Json()["id"];
  // 41 lines of 201 records, about 19 MB: more than the 8 MiB quota.
  auto r = client.Post("/api/v1/jobs", ScanJob(part_id, 20, "fast"));
  ASSERT_EQ(r.status, 507) << r.body;
  EXPECT_TRUE(r.Json().contains("estimate")) << r.body;
  EXPECT_NE(r.body.find("quota"), std::string::npos) << r.body;
  EXPECT_EQ(client.Get("/api/v1/jobs").Json()["items"].size(), 0u);
  // What fits is accepted.
  auto small = client.Post("/api/v1/jobs", ScanJob(part_id, 2, "fast"));
  EXPECT_EQ(small.status, 202) << small.body;
}

// A job whose estimated peak memory exceeds --max-job-memory-bytes is
// refused at submission with 422 and the estimate, by stage; nothing is
// queued, and what fits is accepted with its memory estimate. The limit is
// set between a small and a larger job's estimates, as a server without a
// limit gives them (the chunk buffers, the same for both, depend on the
// cores).
TEST(Faults, AJobOverTheMemoryLimitIsRefusedAtSubmissionWith422) {
  TempDir dir;
  const auto peak = [](const HttpResult& r) {
    return r.Json()["estimate"]["memory"]["peak_bytes"].get<double>();
  };
  double small_peak = 0, large_peak = 0;
  {
    ServerProcess unlimited(dir.path() / "unlimited.db",
                            {"--max-job-memory-bytes", "0"});
    HttpClient client(unlimited.port());
    auto part = client.Request("POST", "/api/v1/parts", kBox);
    ASSERT_EQ(part.status, 201) << part.body;
    const std::string part_id = part.Json()["id"];
    auto small = client.Post("/api/v1/jobs", ScanJob(part_id, 2, "fast"));
    ASSERT_EQ(small.status, 202) << small.body;
    auto large = client.Post("/api/v1/jobs", ScanJob(part_id, 200, "fast"));
    ASSERT_EQ(large.status, 202) << large.body;
    small_peak = peak(small);
    large_peak = peak(large);
    ASSERT_LT(small_peak, large_peak);
    client.Request(
        "POST",
        "/api/v1/jobs/" + large.Json()["id"].get<std::string>() + "/cancel");
  }
  const auto limit =
      static_cast<std::uint64_t>(0.5 * (small_peak + large_peak));
  ServerProcess server(dir.path() / "memory422.db",
                       {"--max-job-memory-bytes", std::to_string(limit)});
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kBox);
  ASSERT_EQ(part.status, 201) << part.body;
  const std::string part_id = part.Json()["id"];
  auto r = client.Post("/api/v1/jobs", ScanJob(part_id, 200, "fast"));
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(peak(r), large_peak) << r.body;
  EXPECT_NE(r.body.find("--max-job-memory-bytes"), std::string::npos);
  EXPECT_NE(r.body.find("\"/scan\""), std::string::npos) << r.body;
  EXPECT_EQ(client.Get("/api/v1/jobs").Json()["items"].size(), 0u);
  auto small = client.Post("/api/v1/jobs", ScanJob(part_id, 2, "fast"));
  EXPECT_EQ(small.status, 202) << small.body;
}

// Another process holds the database's write lock (BEGIN EXCLUSIVE; in WAL
// mode readers go on). What the code does: a statement waits up to the busy
// timeout (5 s, storage::OpenOptions) for the lock, then fails with
// SQLITE_BUSY; the API maps that to 503 with Retry-After. A scan's chunk
// commit waits the same way, so a lock released within the timeout costs the
// scan only time.
TEST(Faults, ADatabaseLockedByAnotherProcessAnswers503AndTheScanWaits) {
  TempDir dir;
  const auto db = dir.path() / "locked.db";
  ServerProcess server(db);
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kBox);
  ASSERT_EQ(part.status, 201) << part.body;
  const std::string part_id = part.Json()["id"];

  // Held for 7 s, longer than the busy timeout: writes answer 503 with
  // Retry-After once the timeout passes.
  {
    storage::Database other(db.string());
    other.Execute("BEGIN EXCLUSIVE");
    const auto locked_at = std::chrono::steady_clock::now();
    HttpClient second(server.port());
    auto write = client.Request("POST", "/api/v1/parts", kBox);
    const auto waited = std::chrono::steady_clock::now() - locked_at;
    EXPECT_EQ(write.status, 503) << write.body;
    EXPECT_EQ(write.Header("retry-after"), "1");
    EXPECT_EQ(write.Header("content-type"), "application/problem+json");
    EXPECT_GE(waited, std::chrono::milliseconds(4500));  // the busy timeout
    EXPECT_LT(waited, std::chrono::seconds(7));          // answered, not hung
    std::cout
        << "[ locked ] POST answered " << write.status << " after "
        << std::chrono::duration_cast<std::chrono::milliseconds>(waited).count()
        << " ms\n";
    // Reads: WAL readers do not wait for the writer, but a read that finds
    // the WAL index locked waits like a write. Either way: an answer, 200 or
    // 503 with Retry-After, never a hang or a 500.
    for (const std::string& target : std::vector<std::string>{
             "/healthz", "/api/v1/parts/" + part_id, "/api/v1/jobs"}) {
      const auto sent = std::chrono::steady_clock::now();
      auto read = second.Get(target);
      EXPECT_TRUE(read.status == 200 ||
                  (read.status == 503 && !read.Header("retry-after").empty()))
          << target << ": " << read.status << " " << read.body;
      EXPECT_LT(std::chrono::steady_clock::now() - sent,
                std::chrono::seconds(7));
      std::cout << "[ locked ] GET " << target << " answered " << read.status
                << "\n";
    }
    std::this_thread::sleep_until(locked_at + std::chrono::seconds(7));
    other.Execute("COMMIT");
  }
  EXPECT_EQ(client.Request("POST", "/api/v1/parts", kBox).status, 201);

  // Held for 3 s while a scan stores its chunks: the commit waits, and the
  // scan completes with every record once.
  auto r = client.Post("/api/v1/jobs", ScanJob(part_id, 10, "realtime"));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = r.Json()["id"];
  WaitForJob(client, id, [](const nlohmann::json& j) {
    return IsTerminal(j) || j["progress"]["points_done"] >= 1024;
  });
  {
    storage::Database other(db.string());
    other.Execute("BEGIN EXCLUSIVE");
    std::this_thread::sleep_for(std::chrono::seconds(3));
    // The scan did not get past its next chunk meanwhile.
    EXPECT_LE(
        client.Get("/api/v1/jobs/" + id).Json()["progress"]["points_done"],
        2048);
    other.Execute("COMMIT");
  }
  auto job = WaitForJob(client, id, IsTerminal);
  ASSERT_EQ(job["state"], "completed") << job.dump();
  EXPECT_EQ(job["progress"]["points_done"], 21 * 201);
  const StoredRecords s = ReadStored(db, id);
  EXPECT_EQ(s.records, 21 * 201);
  EXPECT_EQ(s.scans_row, 21 * 201);
  EXPECT_TRUE(s.contiguous);
  EXPECT_EQ(Integrity(db), "ok");
  auto plan = client.Post("/api/v1/jobs", PlanJob(part_id));
  ASSERT_EQ(plan.status, 202) << plan.body;
  EXPECT_EQ(WaitForJob(client, plan.Json()["id"], IsTerminal)["state"],
            "completed");
}

// A lock held past the busy timeout while a scan stores its chunks: the
// chunk's commit fails, and the runner keeps retrying the job's final state
// until the lock is gone, so the job ends
// "failed" with the reason instead of staying "scanning" until a restart. The
// records it committed stay.
TEST(Faults, ALockOutlastingTheBusyTimeoutFailsTheScanWithItsEndRecorded) {
  TempDir dir;
  const auto db = dir.path() / "outlasting.db";
  ServerProcess server(db);
  HttpClient client(server.port());
  auto part = client.Request("POST", "/api/v1/parts", kBox);
  ASSERT_EQ(part.status, 201) << part.body;
  const std::string part_id = part.Json()["id"];
  auto r = client.Post("/api/v1/jobs", ScanJob(part_id, 10, "realtime"));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = r.Json()["id"];
  WaitForJob(client, id, [](const nlohmann::json& j) {
    return IsTerminal(j) || j["progress"]["points_done"] >= 1024;
  });
  {
    storage::Database other(db.string());
    other.Execute("BEGIN EXCLUSIVE");
    // Past the 5 s busy timeout of the chunk's commit, which fails the scan;
    // recording its end then waits for the lock too (retried past the
    // timeout: JobRunnerTest.TheEndOfAJobIsRecordedAfterALockOutlasting...).
    std::this_thread::sleep_for(std::chrono::seconds(9));
    auto during = client.Get("/api/v1/jobs/" + id);
    if (during.status == 200) {
      EXPECT_FALSE(IsTerminal(during.Json())) << during.body;
    }
    other.Execute("COMMIT");
  }
  auto job = WaitForJob(client, id, IsTerminal, std::chrono::seconds(30));
  ASSERT_EQ(job["state"], "failed") << job.dump() << server.Log();
  std::cout << "[ locked past the timeout ] " << job["error"].dump() << "\n";
  EXPECT_EQ(job["error"]["stage"], "scanning") << job.dump();
  EXPECT_NE(Detail(job).find("locked"), std::string::npos) << job.dump();
  const StoredRecords s = ReadStored(db, id);
  EXPECT_GE(s.records, 1024);
  EXPECT_EQ(s.records, s.scans_row);
  EXPECT_EQ(job["error"]["records_stored"], s.records) << job.dump();
  EXPECT_TRUE(s.contiguous);
  EXPECT_EQ(Integrity(db), "ok");
  EXPECT_EQ(client.Get("/healthz").status, 200);
  EXPECT_EQ(client.Request("POST", "/api/v1/parts", kBox).status, 201);
}

}  // namespace
}  // namespace utcell::testing
