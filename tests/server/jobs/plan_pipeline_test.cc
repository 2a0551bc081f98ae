#include "server/jobs/plan_pipeline.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <climits>
#include <cstdlib>
#include <functional>
#include <span>
#include <stdexcept>
#include <thread>
#include <utility>
#include <vector>

#include "api/part_json.h"
#include "engine/cell/checks.h"
#include "hw/cell_plan.h"
#include "storage/artifact_repository.h"
#include "storage/ids.h"
#include "storage/migrations.h"
#include "storage/part_repository.h"
#include "storage/trajectory_file.h"
#include "tests/server/jobs/whole_plan.h"

namespace utcell::jobs {
namespace {

class PlanPipelineTest : public ::testing::Test {
 protected:
  PlanPipelineTest() {
    context_.database = [this]() -> storage::Database& { return db_; };
    auto decoded = api::DecodePart(nlohmann::json::parse(R"({
      "name": "box", "material": "pmma",
      "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
                "height_mm": 400, "thickness_mm": 12}})"));
    storage::PartRepository parts(db_);
    part_id_ = parts.Insert(api::ToNewPart(decoded)).id;
  }
  // A plan job of `request`, inserted and claimed, with its context: it
  // stops when `stop` says so and publishes to `publish`.
  JobContext Claim(
      const nlohmann::json& request,
      std::function<bool()> stop = [] { return false; },
      std::function<void(const storage::JobRecord&)> publish =
          [](const storage::JobRecord&) {}) {
    storage::JobRepository jobs(db_);
    jobs.Insert({.mode = "plan",
                 .request_json = request.dump(),
                 .part_id = request.at("part_id").get<std::string>()});
    return JobContext(*jobs.ClaimNext(), request, db_, std::move(stop),
                      std::move(publish));
  }
  nlohmann::json Request(double step) {
    return {{"mode", "plan"},
            {"part_id", part_id_},
            {"scan",
             {{"surface", "x+"},
              {"region_mm", {{"u", {200, 300}}, {"v", {100, 300}}}},
              {"scan_axis", "u"},
              {"step_pitch_mm", step},
              {"sampling_pitch_mm", 0.75}}}};
  }
  storage::Database db_ = storage::OpenAndMigrate(":memory:");
  api::ApiContext context_;
  std::string part_id_;
};

TEST_F(PlanPipelineTest, ValidatesAndEstimates) {
  auto mode = PlanJobMode();
  auto request = Request(10);
  api::Validator v(request);
  const api::JobAdmission admission = mode.admit(v, request, context_);
  ASSERT_TRUE(v.ok()) << v.errors()[0].pointer;
  EXPECT_EQ(admission.part_id, part_id_);
  const nlohmann::json& estimate = admission.estimate;
  EXPECT_EQ(estimate["lines"], 21);
  EXPECT_EQ(estimate["points"], 21 * 134);
  nlohmann::json bad = request;
  bad["scan"]["surface"] = "lid";
  api::Validator w(bad);
  mode.admit(w, bad, context_);
  EXPECT_EQ(w.errors()[0].pointer, "/scan/surface");
  nlohmann::json missing = {
      {"mode", "plan"}, {"part_id", "0123456789abcdef"}, {"scan", {}}};
  api::Validator m(missing);
  EXPECT_THROW(mode.admit(m, missing, context_),
               api::ApiError);  // 404 part
}

TEST_F(PlanPipelineTest, StoresTheTrajectoryWithPointFramesOnTheWall) {
  JobContext context = Claim(Request(10));
  PlanPipeline().Run(context);
  const storage::JobRecord& job = context.job();
  storage::ArtifactRepository artifacts(db_);
  auto blob = artifacts.Get(job.id, "trajectory.bin");
  ASSERT_TRUE(blob);
  auto t = storage::DecodeTrajectory(std::string_view(
      reinterpret_cast<const char*>(blob->data.data()), blob->data.size()));
  ASSERT_EQ(t.size(), 21u * 134u);
  for (size_t i = 0; i < t.size(); ++i) {
    // On the x+ wall: x = 520, outward normal +x = the frame's Z axis.
    EXPECT_NEAR(t.X_W_point[i].translation().x(), 520.0, 1e-9);
    EXPECT_NEAR(t.X_W_point[i].linear().col(2).x(), 1.0, 1e-12);
  }
  EXPECT_TRUE(artifacts.Get(job.id, "report.json"));
}

// The StoredTrajectory of a plan's paired trajectory, built field by field.
storage::StoredTrajectory StoredOf(const ScanPlan& plan,
                                   const cell::DualTrajectory& dual,
                                   const nlohmann::json& meta) {
  storage::StoredTrajectory t;
  t.surface = plan.spec.scan.surface;
  t.meta = meta;
  const auto& pts = dual.points;
  for (const cell::PairedPoint& pp : pts) {
    t.line.push_back(pp.point.line);
    t.u_mm.push_back(pp.point.u_mm);
    t.v_mm.push_back(pp.point.v_mm);
    t.X_W_point.push_back(pp.point.X_WP);
    t.positioner_rad.push_back(pp.positioner_rad);
  }
  for (const bool master : {true, false}) {
    storage::StoredTrajectory::Robot r;
    r.role = master ? "master" : "slave";
    r.model = master ? plan.cell.master.name : plan.cell.slave.name;
    r.X_flange_tool =
        master ? plan.cell.master_tool.X_FT : plan.cell.slave_tool.X_FT;
    for (std::size_t i = 0; i < pts.size(); ++i) {
      const kinematics::Joints& q = master ? pts[i].master.q : pts[i].slave.q;
      r.joints_rad.push_back({q[0], q[1], q[2], q[3], q[4], q[5]});
      // The pose the pairing derived, recomputed independently of
      // cell::ToolInW.
      Eigen::Isometry3d X_WTM, X_WTS;
      cell::ProbePoses(pts[i].point.X_WP, pts[i].point.thickness_mm,
                       dual.master_water_path_mm, dual.slave_water_path_mm,
                       dual.master_roll_rad, dual.slave_roll_rad, &X_WTM,
                       &X_WTS);
      r.X_W_tool.push_back(master ? X_WTM : X_WTS);
    }
    t.robots.push_back(std::move(r));
  }
  return t;
}

nlohmann::json TubeRequest(const std::string& tube_id) {
  return {{"mode", "plan"},
          {"part_id", tube_id},
          {"scan",
           {{"surface", "outer"},
            {"region_mm", {{"u", {1400, 1450}}, {"v", {0, 785.3981633974483}}}},
            {"scan_axis", "u"},
            {"step_pitch_mm", 20},
            {"sampling_pitch_mm", 2}}}};
}

std::string InsertTube(storage::Database& db) {
  auto decoded = api::DecodePart(nlohmann::json::parse(R"({
      "name": "tube", "material": "gfrp",
      "shape": {"type": "tube", "outer_diameter_mm": 250, "thickness_mm": 25,
                "length_mm": 1500, "open_ends": 1}})"));
  return storage::PartRepository(db).Insert(api::ToNewPart(decoded)).id;
}

// The planner pairs, solves, checks and encodes the path a block at a time
// and never holds it whole; what it stores is what the engine gives for the
// whole path in memory (tests/server/whole_plan.h), bit for bit: the bytes of
// trajectory.bin are the codec's for that StoredTrajectory, and the report's
// checks are CheckTrajectory's of it. On a box wall (fixed positioner) and
// all round a tube (the positioner turns per point), in the planner's blocks
// and in blocks of 7 and 1000 points, each with the second pass's steps one
// after the other and overlapped on two threads.
TEST_F(PlanPipelineTest, StoredTrajectoryAndReportAreThoseOfTheWholePath) {
  const std::string tube_id = InsertTube(db_);
  for (const nlohmann::json& request : {Request(10), TubeRequest(tube_id)}) {
    nlohmann::json first_report;
    for (const auto& [block, overlap] :
         {std::pair{kPlanBlockPoints, true}, std::pair{kPlanBlockPoints, false},
          std::pair{std::size_t{7}, true}, std::pair{std::size_t{7}, false},
          std::pair{std::size_t{1000}, true}}) {
      SCOPED_TRACE(::testing::Message()
                   << request["scan"]["surface"] << ", blocks of " << block
                   << (overlap ? ", overlapped" : ", in turn"));
      std::vector<std::pair<int64_t, int64_t>> progress;
      JobContext context = Claim(
          request, [] { return false; },
          [&](const storage::JobRecord& r) {
            progress.emplace_back(r.points_done, r.points_total);
          });
      const storage::JobRecord& job = context.job();
      const ScanPlan plan = PlanRasterScan(
          context, testing::PlanSpecOf(context), /*report_progress=*/true,
          /*defer_checkpoint=*/false, block, overlap);
      storage::ArtifactRepository artifacts(db_);
      auto blob = artifacts.Get(job.id, "trajectory.bin");
      ASSERT_TRUE(blob);
      const std::string bytes(reinterpret_cast<const char*>(blob->data.data()),
                              blob->data.size());
      const nlohmann::json meta = storage::DecodeTrajectory(bytes).meta;
      EXPECT_EQ(meta["lines"], plan.raster.lines.size());
      const cell::DualTrajectory whole = testing::WholeTrajectory(plan);
      ASSERT_EQ(plan.points, whole.points.size());
      const std::string expected =
          storage::EncodeTrajectory(StoredOf(plan, whole, meta));
      EXPECT_EQ(bytes.size(), expected.size());
      EXPECT_TRUE(bytes == expected);
      // The estimate at submission bounds it, with 4 KiB for the header.
      EXPECT_GE(storage::EstimateScanTrajectoryBytes(plan.points),
                bytes.size());
      EXPECT_LE(storage::EstimateScanTrajectoryBytes(plan.points),
                bytes.size() + 4096);
      EXPECT_EQ(
          blob->etag,
          storage::ContentEtag(std::as_bytes(std::span<const char>(expected))));
      // Decoded in full: the positioner angles and the tool poses are where
      // the header says they are.
      const storage::StoredTrajectory back = storage::DecodeTrajectory(bytes);
      EXPECT_EQ(back.positioner_rad.size(), whole.points.size());
      ASSERT_EQ(back.robots.size(), 2u);
      EXPECT_EQ(back.robots[1].X_W_tool.size(), whole.points.size());

      // The report's checks are those of the whole path.
      const auto stored_report = artifacts.Get(job.id, "report.json");
      ASSERT_TRUE(stored_report);
      nlohmann::json report = nlohmann::json::parse(
          std::string(reinterpret_cast<const char*>(stored_report->data.data()),
                      stored_report->data.size()));
      const cell::FeasibilityReport checks = cell::CheckTrajectory(
          plan.cell, whole, {.speed_mm_per_s = plan.spec.scan.speed_mm_per_s});
      EXPECT_EQ(report["feasible"], checks.feasible());
      EXPECT_EQ(report["checks"].size(), checks.violations.size());
      EXPECT_EQ(report["min_clearance_mm"], checks.min_clearance_mm);
      EXPECT_EQ(report["min_clearance_index"], checks.min_clearance_index);
      EXPECT_EQ(report["min_clearance_pair"], checks.min_clearance_pair);
      EXPECT_EQ(report["master"], StatsJson(checks.master));
      EXPECT_EQ(report["slave"], StatsJson(checks.slave));
      EXPECT_EQ(report["points"], whole.points.size());
      for (const char* step : {"postprocess", "second_pass", "pair_and_solve",
                               "cell_checks", "encode", "store"})
        EXPECT_TRUE(report["timing_s"].contains(step)) << step;
      report.erase("timing_s");
      if (first_report.is_null()) {
        first_report = report;
      } else {
        EXPECT_EQ(report, first_report);
      }

      // The trigger flags, and none on a line's lead-in and lead-out points.
      EXPECT_TRUE(plan.triggers == testing::WholeTriggers(plan));
      std::size_t lead = 0;
      for (const auto& line : plan.raster.lines)
        lead += line.count - line.scan_points;
      EXPECT_EQ(static_cast<std::size_t>(std::count(
                    plan.triggers.begin(), plan.triggers.end(), false)),
                lead);
      EXPECT_TRUE(plan.raster.points.empty());
      const auto& mid = whole.points[whole.points.size() / 2].point;
      EXPECT_EQ(plan.mid_point.u_mm, mid.u_mm);
      EXPECT_EQ(plan.mid_point.v_mm, mid.v_mm);
      EXPECT_FALSE(plan.motion_error);
      // Planned on two cores, the master's path per surface path is the one
      // the cell's set-up would compute from the whole motion, bit for bit.
      if (overlap && std::thread::hardware_concurrency() >= 2) {
        ASSERT_TRUE(plan.master_path);
        hw::PlannedMotion motion = hw::MotionFromCellPlan(
            plan.cell, whole, plan.spec.scan.speed_mm_per_s);
        for (std::size_t i = 0; i < motion.points.size(); ++i)
          motion.points[i].acquire =
              motion.points[i].acquire && plan.triggers[i];
        EXPECT_EQ(plan.master_path->Ratio(),
                  hw::MasterPathPerSurfaceMm(motion));
      } else if (!overlap) {
        EXPECT_FALSE(plan.master_path);
      }
      // The plan's points are the job's progress, a block at a time (the
      // job context publishes at most every 100 ms, and the last).
      ASSERT_FALSE(progress.empty());
      EXPECT_EQ(progress.back(), std::pair(static_cast<int64_t>(plan.points),
                                           static_cast<int64_t>(plan.points)));
      EXPECT_TRUE(std::is_sorted(progress.begin(), progress.end()));
    }
  }
}

// The encoder on its own: a trajectory given in blocks of any size, in any
// order, is the codec's encoding of it; a block past the end is refused.
TEST_F(PlanPipelineTest, TheEncoderWritesEachBlockIntoEverySection) {
  JobContext context = Claim(TubeRequest(InsertTube(db_)));
  const ScanPlan plan = PlanRasterScan(context, testing::PlanSpecOf(context),
                                       /*report_progress=*/false);
  const cell::DualTrajectory whole = testing::WholeTrajectory(plan);
  const nlohmann::json meta = {{"lines", 3}, {"note", "any meta"}};
  const std::string expected =
      storage::EncodeTrajectory(StoredOf(plan, whole, meta));
  const std::size_t n = whole.points.size();
  for (const std::size_t block : {std::size_t{1}, std::size_t{5}, n}) {
    storage::ScanTrajectoryEncoder encoder(plan.spec.scan.surface, plan.cell,
                                           meta, n);
    ASSERT_EQ(encoder.size(), expected.size());
    std::string bytes(encoder.size(), '\xee');
    const storage::ScanTrajectoryEncoder::Sink sink =
        [&](uint64_t offset, std::string_view piece) {
          ASSERT_LE(offset + piece.size(), bytes.size());
          bytes.replace(offset, piece.size(), piece);
        };
    // Last block first: each lands where its points go.
    std::vector<std::size_t> firsts;
    for (std::size_t first = 0; first < n; first += block)
      firsts.push_back(first);
    for (auto it = firsts.rbegin(); it != firsts.rend(); ++it) {
      const std::size_t m = std::min(block, n - *it);
      encoder.WriteBlock(whole, *it, std::span(whole.points).subspan(*it, m),
                         sink);
    }
    encoder.WriteFixed(sink);
    EXPECT_TRUE(bytes == expected) << "blocks of " << block;
    EXPECT_THROW(
        encoder.WriteBlock(whole, n, std::span(whole.points).first(1), sink),
        std::out_of_range);
  }
}

// A stop request is looked at after each block: the plan stops early and
// stores nothing.
TEST_F(PlanPipelineTest, AStopRequestEndsThePlanBetweenBlocks) {
  int asked = 0;
  JobContext context = Claim(Request(10), [&] { return ++asked > 3; });
  const storage::JobRecord& job = context.job();
  EXPECT_THROW(PlanRasterScan(context, testing::PlanSpecOf(context),
                              /*report_progress=*/true,
                              /*defer_checkpoint=*/false, 100),
               Stopped);
  EXPECT_EQ(asked, 4);
  storage::ArtifactRepository artifacts(db_);
  EXPECT_FALSE(artifacts.Stat(job.id, "trajectory.bin"));
  EXPECT_FALSE(artifacts.Stat(job.id, "report.json"));
}

// Where the plan cannot spill its trajectory (an in-memory database's
// temporary directory is missing), the job fails in its planning stage,
// saying why, and stores nothing.
TEST_F(PlanPipelineTest, ASpillFileThatCannotBeMadeFailsThePlanningStage) {
  JobContext context = Claim(Request(10));
  const storage::JobRecord& job = context.job();
  const char* old_tmpdir = std::getenv("TMPDIR");
  const std::string saved = old_tmpdir != nullptr ? old_tmpdir : "";
  ::setenv("TMPDIR", "/nonexistent/utcell-spill-test", 1);
  try {
    PlanRasterScan(context, testing::PlanSpecOf(context),
                   /*report_progress=*/true);
    ADD_FAILURE() << "planned without a spill file";
  } catch (const StageError& e) {
    EXPECT_EQ(e.stage(), "planning");
    EXPECT_NE(std::string(e.what()).find("spilled"), std::string::npos)
        << e.what();
    EXPECT_EQ(e.extra()["reason"], "io_error");
  }
  if (old_tmpdir != nullptr) {
    ::setenv("TMPDIR", saved.c_str(), 1);
  } else {
    ::unsetenv("TMPDIR");
  }
  EXPECT_FALSE(storage::ArtifactRepository(db_).Stat(job.id, "trajectory.bin"));
}

}  // namespace
}  // namespace utcell::jobs
