#include "api/nde_routes.h"

#include <gtest/gtest.h>
#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif
#include <sys/resource.h>

#include <csignal>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

#include "api/cscan_json.h"
#include "api/routes.h"
#include "engine/imaging/cscan.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/scan_repository.h"
#include "tests/storage/temp_dir.h"

namespace utcell::api {
namespace {

constexpr int kSamples = 200;

/// The handlers over a database file in a directory of its own (the
/// export's temporary files go beside it).
class NdeRoutesTest : public ::testing::Test {
 protected:
  NdeRoutesTest()
      : db_(storage::OpenAndMigrate(dir_.File("t.db"))), jobs_(db_) {
    context_.metrics = &metrics_;
    context_.events = &events_;
    context_.database = [this]() -> storage::Database& { return db_; };
    context_.wake_workers = [] {};
    router_ = BuildRouter(context_);
  }

  Response Get(const std::string& target) {
    Request r;
    r.method = "GET";
    r.target = target;
    ParseTarget(target, r.path, r.query);
    return router_->Dispatch(r);
  }

  /// A completed 4 × 3 scan at 1 mm with its C-scans, every node one record.
  std::string CompletedScan() {
    const std::string id =
        jobs_
            .Insert({.mode = "through_transmission",
                     .request_json = R"({"scan": {"scan_axis": "u",
                                                   "surface": "top"}})"})
            .id;
    storage::ScanRepository scans(db_);
    scans.Create(id,
                 R"({"mode": "through_transmission", "start_us": 10,
                     "sample_rate_mhz": 50, "gain_db": 20,
                     "units": {"full_scale_counts": 2047}})",
                 kSamples, 12, storage::SampleCompression::kBitpack);
    std::vector<storage::ScanRecord> records;
    std::vector<std::int16_t> samples;
    for (int i = 0; i < 12; ++i) {
      storage::ScanRecord r;
      r.u_mm = 5.0 + i % 4;
      r.v_mm = 7.0 + i / 4;
      records.push_back(r);
      for (int j = 0; j < kSamples; ++j)
        samples.push_back(static_cast<std::int16_t>(
            (i * 7919 + std::int64_t{j} * j * 104729) % 4001 - 2000));
    }
    scans.AppendChunk(id, 0, records, samples);
    imaging::Cscan amp{.quantity = imaging::Quantity::kAmplitudeDb,
                       .grid = {5, 7, 1, 1, 4, 3},
                       .values = std::vector<double>(12, -1.5)};
    amp.values[5] = std::numeric_limits<double>::quiet_NaN();
    imaging::Cscan tof = amp;
    tof.quantity = imaging::Quantity::kTimeOfFlightUs;
    storage::ArtifactRepository artifacts(db_);
    artifacts.Put(id, "cscan.json", "application/json", CscanJson(amp).dump());
    artifacts.Put(id, "cscan_tof.json", "application/json",
                  CscanJson(tof).dump());
    artifacts.Put(id, "imaging.json", "application/json",
                  R"({"gate": {"start_us": 11, "length_us": 4,
                               "threshold_percent_fsh": 5},
                      "reference_db_re_full_scale": -12})");
    EXPECT_TRUE(jobs_.ClaimNext());
    jobs_.SetState(id, storage::JobState::kCompleted);
    return id;
  }

  /// The files the export left beside the database.
  std::vector<std::string> Leftovers() const {
    std::vector<std::string> out;
    for (const auto& e : std::filesystem::directory_iterator(
             std::filesystem::path(dir_.File("t.db")).parent_path())) {
      const std::string name = e.path().filename().string();
      if (name.starts_with("t.db.export-")) out.push_back(name);
    }
    return out;
  }

  static std::string Drain(const Response& r) {
    std::string out = r.body;
    if (!r.stream) return out;
    while (r.stream->Poll(out) != StreamSource::State::kEnd) {
    }
    return out;
  }

  storage::testing::TempDir dir_;
  storage::Database db_;
  storage::JobRepository jobs_;
  Metrics metrics_;
  JobEvents events_;
  ApiContext context_;
  std::unique_ptr<Router> router_;
};

TEST_F(NdeRoutesTest, ACompletedScanIsStreamedAsAnHdf5FileAndItsTempGoes) {
  const std::string id = CompletedScan();
  const Response r = Get("/api/v1/jobs/" + id + "/export.nde");
  ASSERT_EQ(r.status, 200) << r.body;
  EXPECT_EQ(r.content_type, "application/x-hdf5");
  EXPECT_NE(r.Header("Content-Disposition").find(id + ".nde"),
            std::string::npos);
  // The name is gone at once; the bytes go with the stream's descriptor.
  EXPECT_TRUE(Leftovers().empty());
  const std::string bytes = Drain(r);
  ASSERT_GT(bytes.size(), 8u);
  EXPECT_EQ(bytes.substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
  EXPECT_GT(bytes.size(), std::size_t{12} * kSamples * 2 / 8);
}

TEST_F(NdeRoutesTest, AnUnknownJobIs404) {
  const Response r = Get("/api/v1/jobs/nosuchjob/export.nde");
  EXPECT_EQ(r.status, 404) << r.body;
}

TEST_F(NdeRoutesTest, AJobStillQueuedOrRunningIs409) {
  const std::string id =
      jobs_.Insert({.mode = "through_transmission", .request_json = "{}"}).id;
  EXPECT_EQ(Get("/api/v1/jobs/" + id + "/export.nde").status, 409);
  ASSERT_TRUE(jobs_.ClaimNext());
  const Response r = Get("/api/v1/jobs/" + id + "/export.nde");
  EXPECT_EQ(r.status, 409) << r.body;
}

TEST_F(NdeRoutesTest, APlanJobIs422NamingTheJob) {
  const std::string id =
      jobs_.Insert({.mode = "plan", .request_json = "{}"}).id;
  const Response r = Get("/api/v1/jobs/" + id + "/export.nde");
  EXPECT_EQ(r.status, 422) << r.body;
  EXPECT_EQ(nlohmann::json::parse(r.body)["errors"][0]["pointer"], "/id");
}

TEST_F(NdeRoutesTest, AFinishedJobWithoutCscansIs404) {
  const std::string id =
      jobs_.Insert({.mode = "through_transmission", .request_json = "{}"}).id;
  ASSERT_TRUE(jobs_.ClaimNext());
  jobs_.SetState(id, storage::JobState::kFailed);
  const Response r = Get("/api/v1/jobs/" + id + "/export.nde");
  EXPECT_EQ(r.status, 404) << r.body;
}

TEST_F(NdeRoutesTest, ADiskThatFillsIs507AndNothingIsLeft) {
  const std::string id = CompletedScan();
  // A file-size limit makes the file system refuse the write past 4 KiB
  // (EFBIG, as ENOSPC would): the export's HDF5 file is larger.
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto previous = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4 * 1024;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  // HDF5 cannot close a file whose metadata it failed to flush: it keeps that
  // metadata (about 0.5 MiB) until the process ends, a leak of a failed export
  // that docs/nde-export.md names. LeakSanitizer is told to ignore what this
  // thread allocates during the failing export (HDF5 is called on it), and
  // nothing else.
#if defined(__SANITIZE_ADDRESS__)
  __lsan_disable();
#endif
  const Response r = Get("/api/v1/jobs/" + id + "/export.nde");
#if defined(__SANITIZE_ADDRESS__)
  __lsan_enable();
#endif
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, previous);
  ASSERT_EQ(r.status, 507) << r.body;
  EXPECT_EQ(r.content_type, "application/problem+json");
  EXPECT_EQ(nlohmann::json::parse(r.body)["reason"], "disk_full") << r.body;
  EXPECT_EQ(r.stream, nullptr);
  EXPECT_TRUE(Leftovers().empty());
  // The disk has room again: the next export is whole.
  const Response again = Get("/api/v1/jobs/" + id + "/export.nde");
  ASSERT_EQ(again.status, 200) << again.body;
  EXPECT_EQ(Drain(again).substr(0, 8), std::string("\x89HDF\r\n\x1a\n", 8));
}

TEST_F(NdeRoutesTest, AServerRemovesItsOwnStaleExportsOnly) {
  const auto dir = std::filesystem::path(dir_.File("t.db")).parent_path();
  std::ofstream(dir / "t.db.export-abc-123456.nde") << "partial";
  std::ofstream(dir / "u.db.export-abc-123456.nde") << "another server's";
  std::ofstream(dir / "t.db.export-notes.txt") << "not an export";
  EXPECT_EQ(RemoveStaleNdeExports(dir_.File("t.db")), 1);
  EXPECT_FALSE(std::filesystem::exists(dir / "t.db.export-abc-123456.nde"));
  EXPECT_TRUE(std::filesystem::exists(dir / "u.db.export-abc-123456.nde"));
  EXPECT_TRUE(std::filesystem::exists(dir / "t.db.export-notes.txt"));
  EXPECT_EQ(RemoveStaleNdeExports(":memory:"), 0);
}

}  // namespace
}  // namespace utcell::api
