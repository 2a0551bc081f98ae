#include "server/jobs/scan_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "api/part_json.h"
#include "api/problem.h"
#include "engine/cell/pairing.h"
#include "engine/planning/raster.h"
#include "hw/cell_plan.h"
#include "server/jobs/estimates.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/part_repository.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"
#include "storage/trajectory_reader.h"
#include "tests/server/jobs/whole_plan.h"
#include "tests/storage/temp_dir.h"

namespace utcell::jobs {
namespace {

class ScanPipelineTest : public ::testing::Test {
 protected:
  ScanPipelineTest() {
    context_.database = [this]() -> storage::Database& { return db_; };
    part_id_ = InsertBox(db_);
  }

  /// The PMMA box with an 8 mm disc under the patch of Request(); its id.
  static std::string InsertBox(storage::Database& db) {
    auto decoded = api::DecodePart(nlohmann::json::parse(R"({
      "name": "box", "material": "pmma",
      "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
                "height_mm": 400, "thickness_mm": 12},
      "defects": [{"type": "disc", "surface": "x+", "center_mm": [210, 200],
                   "diameter_mm": 8, "depth_mm": 0, "transmission": 0}]})"));
    return storage::PartRepository(db).Insert(api::ToNewPart(decoded)).id;
  }

  /// A 20 × 2 mm patch at 0.5 mm: 5 lines of 41 records, over the defect.
  nlohmann::json Request() const {
    return {{"mode", "through_transmission"},
            {"part_id", part_id_},
            {"scan",
             {{"surface", "x+"},
              {"region_mm", {{"u", {200, 220}}, {"v", {199, 201}}}},
              {"step_pitch_mm", 0.5},
              {"sampling_pitch_mm", 0.5},
              {"speed_mm_per_s", 50}}},
            {"ultrasound",
             {{"water_path_mm", "optimal"},
              {"gain_db", 20},
              {"sample_rate_mhz", 25},
              {"record_length_us", 16}}},
            {"emulation", {{"seed", 4}}}};
  }

  std::string Validate(const nlohmann::json& request,
                       nlohmann::json* estimate = nullptr) {
    api::Validator v(request);
    const api::JobAdmission admission =
        ScanJobMode().admit(v, request, context_);
    if (estimate) *estimate = admission.estimate;
    return v.ok() ? "" : v.errors().front().pointer;
  }

  /// Runs the job to its end (or the Stopped/StageError it throws); `stop`
  /// is asked at every chunk.
  void Run(
      const storage::JobRecord& claimed, const nlohmann::json& request,
      std::function<bool()> stop = [] { return false; },
      std::size_t chunk = 64) {
    JobContext context(claimed, request, db_, std::move(stop),
                       [](const storage::JobRecord&) {});
    ScanPipeline(ScanPipeline::Options{.chunk_records = chunk}).Run(context);
  }

  storage::Database db_ = storage::OpenAndMigrate(":memory:");
  api::ApiContext context_;
  std::string part_id_;
};

TEST_F(ScanPipelineTest, ValidatesEstimatesAndRefusesWhatTheCellCannotDo) {
  nlohmann::json estimate;
  EXPECT_EQ(Validate(Request(), &estimate), "");
  EXPECT_EQ(estimate["points"], 5 * 41);
  EXPECT_EQ(estimate["ascan_bytes"], 5 * 41 * 400 * 2);
  EXPECT_EQ(estimate["disk_bytes"],
            5 * 41 * (400 * 2 + static_cast<int>(storage::kScanRecordBytes)));
  // trajectory.bin: 412 bytes a plan point (lead points too) and its header.
  EXPECT_GE(estimate["trajectory_bytes"].get<double>(), 5 * 41 * 412.0);
  EXPECT_LT(estimate["trajectory_bytes"].get<double>(),
            2 * 5 * 41 * 412.0 + 8192);
  EXPECT_EQ(estimate["cscan_bytes"], 5 * 41 * kCscanArtifactBytesPerCell);
  // The memory estimate by stage; its peak is the largest.
  const nlohmann::json& memory = estimate["memory"];
  double largest = 0;
  for (const char* stage : {"planning_bytes", "cell_setup_bytes",
                            "scanning_bytes", "imaging_bytes"}) {
    EXPECT_GT(memory[stage].get<double>(), 0) << stage;
    largest = std::max(largest, memory[stage].get<double>());
  }
  EXPECT_EQ(memory["peak_bytes"].get<double>(), std::floor(largest));
  // Over the limit: 422 naming the scan, with the estimate.
  context_.limits.max_job_memory_bytes = 1 << 20;
  try {
    Validate(Request());
    ADD_FAILURE() << "a job over the memory limit was accepted";
  } catch (const api::ApiError& e) {
    EXPECT_EQ(e.status(), 422);
    EXPECT_NE(std::string(e.what()).find("--max-job-memory-bytes"),
              std::string::npos)
        << e.what();
  }
  context_.limits.max_job_memory_bytes = 0;

  auto r = Request();
  r["scan"]["speed_mm_per_s"] = 1000;
  r["scan"]["sampling_pitch_mm"] = 0.1;  // 10 kHz > the 5 kHz PRF
  r["scan"]["step_pitch_mm"] = 0.5;
  EXPECT_EQ(Validate(r), "/scan/speed_mm_per_s");
  r = Request();
  r["emulation"]["clock"] = "sundial";
  EXPECT_EQ(Validate(r), "/emulation/clock");
  r = Request();
  r["emulation"]["noise_db"] = 3;
  EXPECT_EQ(Validate(r), "/emulation/noise_db");
  r = Request();
  r["ultrasound"]["gain_db"] = 200;
  EXPECT_EQ(Validate(r), "/ultrasound/gain_db");
  r = Request();
  r["imaging"] = {{"gate", {{"length_us", 0}}}};
  EXPECT_EQ(Validate(r), "/imaging/gate/length_us");
  r = Request();
  r["imaging"] = {{"threshold_db", 2}, {"palette", "jet"}};
  EXPECT_EQ(Validate(r), "/imaging/palette");
}

// Long records are stored in smaller chunks (ChunkRecords): 1000 µs at
// 25 MHz is 25 000 samples, 167 records in 8 MiB, so the 205 records take 2
// chunks where 400-sample records take one of 1024.
TEST_F(ScanPipelineTest, LongRecordsGoIntoSmallerChunks) {
  storage::JobRepository jobs(db_);
  auto request = Request();
  request["ultrasound"]["record_length_us"] = 1000;
  auto job = jobs.Insert({.mode = "through_transmission",
                          .request_json = request.dump(),
                          .part_id = part_id_});
  Run(
      *jobs.ClaimNext(), request, [] { return false; }, 1024);
  const auto info = storage::ScanRepository(db_).Info(job.id);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->samples_per_record, 25'000);
  EXPECT_EQ(info->records_stored, 5 * 41);
  EXPECT_EQ(info->chunks, 2);
  const auto last = storage::ScanRepository(db_).Get(job.id, 5 * 41 - 1);
  ASSERT_TRUE(last);
  EXPECT_EQ(last->samples.size(), 25'000u);
}

TEST_F(ScanPipelineTest, StoresEveryRecordWithItsSettingsAndStatistics) {
  storage::JobRepository jobs(db_);
  const auto request = Request();
  auto job = jobs.Insert({.mode = "through_transmission",
                          .request_json = request.dump(),
                          .part_id = part_id_});
  Run(*jobs.ClaimNext(), request);

  storage::ScanRepository scans(db_);
  auto info = scans.Info(job.id);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->records_stored, 5 * 41);
  EXPECT_EQ(info->records_expected, 5 * 41);
  EXPECT_EQ(info->samples_per_record, 400);
  EXPECT_EQ(info->chunks, 4);  // 64-record chunks
  const auto settings = nlohmann::json::parse(info->settings_json);
  EXPECT_EQ(settings["sample_rate_mhz"], 25.0);
  EXPECT_EQ(settings["wall"]["material"]["name"], "pmma");
  EXPECT_EQ(settings["wall"]["thickness_mm"], 12.0);
  // "optimal": the last on-axis maximum of 2.25 MHz / 12.7 mm in water lies in
  // seed 000's 58–70 mm.
  EXPECT_GT(settings["water_path_tx_mm"].get<double>(), 58.0);
  EXPECT_LT(settings["water_path_tx_mm"].get<double>(), 70.0);

  // The direct arrival lies in the record: sample 0 is 4 µs before it.
  auto beside = scans.Nearest(job.id, 200, 199);
  auto over = scans.Nearest(job.id, 210, 200);
  ASSERT_TRUE(beside && over);
  const auto peak = [](const std::vector<std::int16_t>& s) {
    int p = 0;
    for (auto x : s) p = std::max(p, std::abs(static_cast<int>(x)));
    return p;
  };
  EXPECT_GT(peak(beside->samples), 100);
  // An 8 mm air disc under most of the 12.7 mm beam: a large drop.
  EXPECT_LT(peak(over->samples), 0.7 * peak(beside->samples));
  // Poses from the encoders: the slave probe outside the x+ wall (x > 520),
  // the master's inside (x < 508).
  EXPECT_GT(over->record.p_W_TS[0], 520.0);
  EXPECT_LT(over->record.p_W_TM[0], 508.0);

  storage::ArtifactRepository artifacts(db_);
  auto acq = artifacts.Get(job.id, "acquisition.json");
  ASSERT_TRUE(acq);
  const auto a = nlohmann::json::parse(std::string(
      reinterpret_cast<const char*>(acq->data.data()), acq->data.size()));
  EXPECT_EQ(a["records"], 5 * 41);
  EXPECT_EQ(a["missed_triggers"], 0);
  EXPECT_TRUE(artifacts.Get(job.id, "trajectory.bin"));
  EXPECT_TRUE(artifacts.Get(job.id, "report.json"));
}

// The imaging stage reads a database file in a range of records per core,
// each on its own connection, and encodes the texts on one core while the
// picture and the mesh are on the other; an in-memory database on the job's
// connection and thread alone: the same C-scans and files either way (the
// picture names its job, whose id differs between the two databases).
TEST_F(ScanPipelineTest, ImagingAFileOnEveryCoreGivesTheCscansOfOneThread) {
  const auto request = Request();
  const auto run = [&](storage::Database& db) {
    nlohmann::json r = request;
    r["part_id"] = InsertBox(db);
    storage::JobRepository jobs(db);
    const auto job = jobs.Insert({.mode = "through_transmission",
                                  .request_json = r.dump(),
                                  .part_id = r["part_id"]});
    JobContext context(
        *jobs.ClaimNext(), r, db, [] { return false; },
        [](const storage::JobRecord&) {});
    ScanPipeline(ScanPipeline::Options{.chunk_records = 64}).Run(context);
    storage::ArtifactRepository artifacts(db);
    std::map<std::string, std::string> out;
    for (const char* name :
         {"cscan.json", "cscan_tof.json", "cscan.csv", "indications.json",
          "cscan3d.ply", "cscan3d.glb"}) {
      const auto a = artifacts.Get(job.id, name);
      EXPECT_TRUE(a) << name;
      if (a) out[name] = a->etag;
    }
    const auto imaging = artifacts.Get(job.id, "imaging.json");
    EXPECT_TRUE(imaging);
    if (imaging) {
      auto j = nlohmann::json::parse(
          std::string(reinterpret_cast<const char*>(imaging->data.data()),
                      imaging->data.size()));
      EXPECT_TRUE(j.contains("timing_s"));
      // A database file's imaging reads the acquisition's gates; in memory
      // it decodes the records.
      EXPECT_TRUE(
          j["timing_s"].contains(db.is_memory() ? "decode_and_gate" : "gate"));
      j.erase("timing_s");
      out["imaging.json"] = j.dump();
    }
    return out;
  };
  storage::testing::TempDir dir;
  storage::Database file = storage::OpenAndMigrate(dir.File("scan.db"));
  storage::Database memory = storage::OpenAndMigrate(":memory:");
  const auto from_file = run(file);
  const auto from_memory = run(memory);
  ASSERT_EQ(from_file.size(), 7u);
  EXPECT_EQ(from_file, from_memory);
  EXPECT_NE(from_file.at("imaging.json").find("\"gated\":205"),
            std::string::npos);
  // The file database's scan went into the job's scan file, many chunks a
  // transaction; the in-memory one's into itself, a chunk each: the same
  // records either way.
  const storage::ScanFiles files(file.filename());
  const std::vector<std::string> ids = files.JobIds();
  ASSERT_EQ(ids.size(), 1u);
  EXPECT_FALSE(storage::ScanRepository(file).Info(ids[0]));
  std::optional<storage::Database> scan_file = files.OpenForReading(ids[0]);
  ASSERT_TRUE(scan_file);
  const auto in_file = storage::ScanRepository(*scan_file).Info(ids[0]);
  ASSERT_TRUE(in_file);
  const auto in_memory = storage::ScanRepository(memory).Info(ids[0]);
  EXPECT_FALSE(in_memory);  // ids differ between the databases
  EXPECT_EQ(in_file->records_stored, 205);
  EXPECT_EQ(in_file->chunks, (in_file->records_stored + 63) / 64);
}

TEST_F(ScanPipelineTest, AResumedRunStoresWhatAnUninterruptedRunStores) {
  storage::JobRepository jobs(db_);
  const auto request = Request();
  // Reference: one uninterrupted run.
  auto full = jobs.Insert({.mode = "through_transmission",
                           .request_json = request.dump(),
                           .part_id = part_id_});
  Run(*jobs.ClaimNext(), request);

  // A run stopped after its second chunk, then resumed from its checkpoint.
  auto job = jobs.Insert({.mode = "through_transmission",
                          .request_json = request.dump(),
                          .part_id = part_id_});
  storage::ScanRepository scans(db_);
  // 8-record chunks: the acquisition runs at most a few queued chunks ahead
  // of the sink, so a stop after 64 records lands well before the end.
  EXPECT_THROW(Run(
                   *jobs.ClaimNext(), request,
                   [&] {
                     auto info = scans.Info(job.id);
                     return info && info->records_stored >= 64;
                   },
                   8),
               Stopped);
  const std::int64_t stopped_at = scans.Info(job.id)->records_stored;
  EXPECT_GT(stopped_at, 0);
  EXPECT_LT(stopped_at, 5 * 41);
  auto record = jobs.Get(job.id);
  ASSERT_TRUE(record->checkpoint_json);
  EXPECT_EQ(nlohmann::json::parse(*record->checkpoint_json)["records"],
            stopped_at);
  Run(*record, request);  // resume: the checkpoint is in the record

  ASSERT_EQ(scans.Info(job.id)->records_stored, 5 * 41);
  for (std::int64_t i = 0; i < 5 * 41; ++i) {
    auto a = scans.Get(full.id, i);
    auto b = scans.Get(job.id, i);
    ASSERT_TRUE(a && b) << i;
    ASSERT_EQ(a->samples, b->samples) << "record " << i;
    ASSERT_EQ(a->record.u_mm, b->record.u_mm) << i;
    ASSERT_EQ(a->record.time_s, b->record.time_s) << i;
  }
}

// On a database file the imaging reads the gates the acquisition kept
// (StoringSink::KeepGates); a resumed job has them for its last records
// only, and decodes the stored records: the same artifacts either way.
TEST_F(ScanPipelineTest,
       AResumedFileJobDecodesAndImagesAsTheAcquisitionsGates) {
  storage::testing::TempDir dir;
  storage::Database db = storage::OpenAndMigrate(dir.File("gates.db"));
  nlohmann::json request = Request();
  request["part_id"] = InsertBox(db);
  storage::JobRepository jobs(db);
  const auto run = [&](const storage::JobRecord& claimed,
                       std::function<bool()> stop, std::size_t chunk) {
    JobContext context(claimed, request, db, std::move(stop),
                       [](const storage::JobRecord&) {});
    ScanPipeline(ScanPipeline::Options{.chunk_records = chunk}).Run(context);
  };
  const auto artifacts_of = [&](const std::string& id, std::string* gating) {
    storage::ArtifactRepository artifacts(db);
    std::map<std::string, std::string> out;
    for (const char* name :
         {"cscan.json", "cscan_tof.json", "cscan.csv", "indications.json",
          "cscan.png", "cscan3d.ply", "cscan3d.glb"}) {
      const auto a = artifacts.Get(id, name);
      EXPECT_TRUE(a) << name;
      if (a) out[name] = a->etag;
    }
    const auto imaging = artifacts.Get(id, "imaging.json");
    EXPECT_TRUE(imaging);
    if (imaging) {
      auto j = nlohmann::json::parse(
          std::string(reinterpret_cast<const char*>(imaging->data.data()),
                      imaging->data.size()));
      *gating = j["timing_s"].contains("gate") ? "gate" : "decode";
      j.erase("timing_s");
      out["imaging.json"] = j.dump();
    }
    return out;
  };
  const auto full = jobs.Insert({.mode = "through_transmission",
                                 .request_json = request.dump(),
                                 .part_id = request["part_id"]});
  // The same job id in both runs' pictures: the second inserts its own.
  run(
      *jobs.ClaimNext(), [] { return false; }, 64);
  std::string full_gating;
  const auto uninterrupted = artifacts_of(full.id, &full_gating);
  EXPECT_EQ(full_gating, "gate");

  const auto job = jobs.Insert({.mode = "through_transmission",
                                .request_json = request.dump(),
                                .part_id = request["part_id"]});
  const storage::ScanFiles files(db.filename());
  EXPECT_THROW(run(
                   *jobs.ClaimNext(),
                   [&] {
                     auto scan = files.OpenForReading(job.id);
                     if (!scan) return false;
                     auto info = storage::ScanRepository(*scan).Info(job.id);
                     return info && info->records_stored >= 64;
                   },
                   8),
               Stopped);
  run(
      *jobs.Get(job.id), [] { return false; }, 8);
  std::string resumed_gating;
  auto resumed = artifacts_of(job.id, &resumed_gating);
  EXPECT_EQ(resumed_gating, "decode");
  // The picture names its job.
  EXPECT_NE(resumed.at("cscan.png"), uninterrupted.at("cscan.png"));
  resumed.erase("cscan.png");
  auto expected = uninterrupted;
  expected.erase("cscan.png");
  EXPECT_EQ(resumed, expected);
}

// On a database file the scan file's own count is the checkpoint: a crash
// between a scan file's commit and the job's checkpoint in the main database
// leaves the job's lagging (or unset), and the resume starts where the file
// ends. A job checkpoint ahead of the file (records lost) cannot resume; one
// with no scan file at all starts the scan again.
TEST_F(ScanPipelineTest, AScanFileResumesFromItsOwnCountWhenTheJobsLags) {
  storage::testing::TempDir dir;
  storage::Database db = storage::OpenAndMigrate(dir.File("resume.db"));
  const storage::ScanFiles files(db.filename());
  nlohmann::json request = Request();
  request["part_id"] = InsertBox(db);
  storage::JobRepository jobs(db);
  const auto run = [&](const storage::JobRecord& job) {
    JobContext context(
        job, request, db, [] { return false; },
        [](const storage::JobRecord&) {});
    ScanPipeline(ScanPipeline::Options{.chunk_records = 64}).Run(context);
  };
  const storage::NewJob new_job{.mode = "through_transmission",
                                .request_json = request.dump(),
                                .part_id = request["part_id"]};
  const std::string full = jobs.Insert(new_job).id;
  run(*jobs.ClaimNext());
  std::optional<storage::Database> reference = files.OpenForReading(full);
  ASSERT_TRUE(reference);
  storage::ScanRepository reference_scans(*reference);
  const storage::ScanInfo info = *reference_scans.Info(full);
  ASSERT_EQ(info.records_stored, 5 * 41);

  // What the first two chunks' commit left before the crash: a scan file
  // with 128 records, and the job's checkpoint at `checkpoint` records.
  const auto interrupted = [&](std::optional<std::int64_t> checkpoint) {
    const std::string id = jobs.Insert(new_job).id;
    storage::Database file = files.OpenForWriting(id);
    storage::ScanRepository scans(file);
    storage::Transaction tx(file);
    scans.Create(id, info.settings_json, info.samples_per_record,
                 info.records_expected, info.compression, info.zstd_level);
    reference_scans.ForEachChunk(full,
                                 [&](const storage::ScanChunkView& c) {
                                   scans.AppendChunk(id, c.first_record,
                                                     c.records, c.samples);
                                 },
                                 {0, 128});
    tx.Commit();
    if (checkpoint)
      jobs.SaveCheckpoint(id, nlohmann::json{{"records", *checkpoint}}.dump());
    return *jobs.ClaimNext();
  };
  for (const std::optional<std::int64_t> lagging :
       {std::optional<std::int64_t>{}, std::optional<std::int64_t>{64}}) {
    const storage::JobRecord job = interrupted(lagging);
    run(job);
    std::optional<storage::Database> file = files.OpenForReading(job.id);
    ASSERT_TRUE(file);
    storage::ScanRepository scans(*file);
    ASSERT_EQ(scans.Info(job.id)->records_stored, 5 * 41);
    for (std::int64_t i = 0; i < 5 * 41; ++i) {
      auto a = reference_scans.Get(full, i);
      auto b = scans.Get(job.id, i);
      ASSERT_TRUE(a && b) << i;
      ASSERT_EQ(a->samples, b->samples) << "record " << i;
      ASSERT_EQ(a->record.time_s, b->record.time_s) << i;
    }
    EXPECT_EQ(nlohmann::json::parse(*jobs.Get(job.id)->checkpoint_json),
              (nlohmann::json{{"records", 5 * 41}}));
  }
  // A checkpoint whose scan file is gone: the scan starts again.
  {
    const std::string id = jobs.Insert(new_job).id;
    jobs.SaveCheckpoint(id, nlohmann::json{{"records", 128}}.dump());
    const storage::JobRecord job = *jobs.ClaimNext();
    run(job);
    std::optional<storage::Database> file = files.OpenForReading(id);
    ASSERT_TRUE(file);
    storage::ScanRepository scans(*file);
    EXPECT_EQ(scans.Info(id)->records_stored, 5 * 41);
    EXPECT_EQ(scans.Get(id, 0)->samples, reference_scans.Get(full, 0)->samples);
    EXPECT_EQ(scans.Get(id, 204)->samples,
              reference_scans.Get(full, 204)->samples);
  }
  const storage::JobRecord ahead = interrupted(192);
  try {
    run(ahead);
    FAIL() << "a checkpoint ahead of the scan file resumed";
  } catch (const StageError& e) {
    EXPECT_EQ(e.stage(), "scanning");
    EXPECT_NE(std::string(e.what()).find("cannot resume"), std::string::npos)
        << e.what();
  }
}

TEST_F(ScanPipelineTest, AControllerFaultFailsTheScanStageAndKeepsTheRecords) {
  storage::JobRepository jobs(db_);
  auto request = Request();
  request["emulation"]["controller_stop_at_point"] = 100;
  auto job = jobs.Insert({.mode = "through_transmission",
                          .request_json = request.dump(),
                          .part_id = part_id_});
  try {
    Run(*jobs.ClaimNext(), request);
    FAIL() << "expected the scanning stage to fail";
  } catch (const StageError& e) {
    EXPECT_EQ(e.stage(), "scanning");
    EXPECT_GT(e.extra()["records_stored"].get<std::int64_t>(), 0);
  }
  storage::ScanRepository scans(db_);
  EXPECT_GT(scans.Info(job.id)->records_stored, 0);
  EXPECT_LT(scans.Info(job.id)->records_stored, 5 * 41);
}

// The motion read back from trajectory.bin is the one the paired trajectory
// gives, bit for bit, on a fixed positioner (the box) and a tracking one (the
// tube all round); a trajectory.bin that is missing or of another plan is a
// storage::TrajectoryError (the scanning stage's error: jobs::InStage).
TEST_F(ScanPipelineTest, TheMotionReadBackFromTrajectoryBinIsTheCellPlans) {
  auto tube_part = api::DecodePart(nlohmann::json::parse(R"({
      "name": "tube", "material": "gfrp",
      "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
                "length_mm": 1500, "open_ends": 1}})"));
  nlohmann::json tube = Request();
  tube["part_id"] =
      storage::PartRepository(db_).Insert(api::ToNewPart(tube_part)).id;
  tube["scan"] = {
      {"surface", "outer"},
      {"region_mm", {{"u", {1400, 1420}}, {"v", {0, 785.3981633974483}}}},
      {"scan_axis", "u"},
      {"step_pitch_mm", 20},
      {"sampling_pitch_mm", 2},
      {"speed_mm_per_s", 50}};
  storage::JobRepository jobs(db_);
  for (const nlohmann::json& request : {Request(), tube}) {
    const auto job = jobs.Insert({.mode = "through_transmission",
                                  .request_json = request.dump(),
                                  .part_id = request["part_id"]});
    JobContext context(
        *jobs.ClaimNext(), request, db_, [] { return false; },
        [](const storage::JobRecord&) {});
    const ScanPlan plan = PlanRasterScan(context, testing::ScanSpecOf(context),
                                         /*report_progress=*/false);
    const double speed = plan.spec.scan.speed_mm_per_s;
    // The paired trajectory computed whole, which the planner never holds.
    const hw::PlannedMotion want = hw::MotionFromCellPlan(
        plan.cell, testing::WholeTrajectory(plan), speed);
    const std::size_t n = plan.points;
    const hw::PlannedMotion got =
        storage::MotionFromStoredTrajectory(db_, job.id, plan.cell, n, speed);
    EXPECT_EQ(got.positioner.has_value(),
              request["scan"]["surface"] == "outer");
    EXPECT_EQ(got.positioner.has_value(), want.positioner.has_value());
    EXPECT_TRUE(got.X_WM.matrix() == want.X_WM.matrix());
    EXPECT_TRUE(got.X_WS.matrix() == want.X_WS.matrix());
    EXPECT_TRUE(got.X_FMTM.matrix() == want.X_FMTM.matrix());
    EXPECT_TRUE(got.X_FSTS.matrix() == want.X_FSTS.matrix());
    EXPECT_EQ(got.speed_mm_per_s, want.speed_mm_per_s);
    EXPECT_EQ(got.master_model.name, want.master_model.name);
    ASSERT_EQ(got.points.size(), want.points.size());
    for (std::size_t i = 0; i < n; ++i) {
      const hw::PlannedPoint& a = got.points[i];
      const hw::PlannedPoint& b = want.points[i];
      ASSERT_TRUE(a.q_master == b.q_master && a.q_slave == b.q_slave &&
                  a.u_mm == b.u_mm && a.v_mm == b.v_mm &&
                  a.positioner_rad == b.positioner_rad && a.line == b.line &&
                  a.acquire == b.acquire)
          << "point " << i;
    }
    if (want.positioner) {
      std::size_t turning = 0;
      for (const auto& p : got.points) turning += p.positioner_rad != 0.0;
      EXPECT_GT(turning, n / 2);
    }
    for (const std::size_t wrong : {n - 1, n + 1}) {
      try {
        storage::MotionFromStoredTrajectory(db_, job.id, plan.cell, wrong,
                                            speed);
        ADD_FAILURE() << "a plan of " << wrong << " points was accepted";
      } catch (const storage::TrajectoryError&) {
      }
    }
    storage::ArtifactRepository(db_).Delete(job.id, "trajectory.bin");
    EXPECT_THROW(
        storage::MotionFromStoredTrajectory(db_, job.id, plan.cell, n, speed),
        storage::TrajectoryError);
  }
}

}  // namespace
}  // namespace utcell::jobs
