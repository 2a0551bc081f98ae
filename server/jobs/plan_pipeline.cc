#include "server/jobs/plan_pipeline.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <system_error>
#include <vector>

#include "api/part_json.h"
#include "api/scan_json.h"
#include "api/weld_routes.h"
#include "engine/cell/cell.h"
#include "engine/cell/checks.h"
#include "engine/cell/obstacles.h"
#include "engine/cell/pairing.h"
#include "engine/core/errors.h"
#include "engine/planning/postprocess.h"
#include "engine/ultrasound/beam.h"
#include "engine/ultrasound/materials.h"
#include "engine/welds/trajectory.h"
#include "hw/cell_plan.h"
#include "server/jobs/estimates.h"
#include "server/jobs/job_cell.h"
#include "server/jobs/parallel.h"
#include "server/jobs/program_motion.h"
#include "server/jobs/spill_file.h"
#include "storage/artifact_repository.h"
#include "storage/part_repository.h"
#include "storage/trajectory_file.h"

namespace utcell::jobs {

double ActualSamplingPitchMm(const ScanPlan& plan) {
  std::vector<double> pitches;
  for (const auto& line : plan.raster.lines)
    if (line.sampling_pitch_mm > 0) pitches.push_back(line.sampling_pitch_mm);
  if (pitches.empty()) return plan.spec.scan.raster.sampling_pitch_mm;
  std::nth_element(pitches.begin(), pitches.begin() + pitches.size() / 2,
                   pitches.end());
  return pitches[pitches.size() / 2];
}

namespace {}  // namespace

double WaterPathMm(const api::UltrasoundSpec& ultrasound) {
  if (ultrasound.water_path_mm) return *ultrasound.water_path_mm;
  const ultrasound::Probe p{ultrasound.probe.frequency_mhz,
                            ultrasound.probe.element_diameter_mm};
  return ultrasound::OptimalWaterPath(p, *ultrasound::FindMaterial("water"))
      .peak_mm;
}

namespace {

double Deg(double rad) { return rad * 57.29577951308232; }

/// A plan job on a weld geometry part is a pipe-weld plan for the RRPR
/// manipulator (seed 001): the body of POST /welds/plan with the part's
/// geometry as its weld.
std::optional<nlohmann::json> WeldPlanBody(storage::Database& db,
                                           const std::string& id,
                                           const nlohmann::json& request) {
  storage::PartRepository parts(db);
  auto record = parts.Get(id, /*with_mesh=*/false);
  if (!record || !api::IsWeldShapeType(record->shape_type)) return std::nullopt;
  nlohmann::json spec = nlohmann::json::parse(record->spec_json);
  nlohmann::json body = {{"weld", spec.at("shape")}};
  for (const char* key : {"motion", "reparametrization", "manipulator",
                          "max_points", "singularity_margin_mm"}) {
    if (request.contains(key)) body[key] = request[key];
  }
  return body;
}

}  // namespace

nlohmann::json ViolationJson(const cell::Violation& v) {
  const bool angle = v.unit == "rad";
  return {{"check", v.check},
          {"robot", v.robot},
          {"first_index", v.first_index},
          {"count", v.count},
          {"worst_value", angle ? Deg(v.worst_value) : v.worst_value},
          {"limit", angle ? Deg(v.limit) : v.limit},
          {"unit", angle ? "deg" : v.unit},
          {"message", v.message}};
}

nlohmann::json StatsJson(const cell::RobotStats& s) {
  return {{"unsolved_points", s.unsolved},
          {"min_joint_limit_margin_deg", Deg(s.min_limit_margin_rad)},
          {"min_wrist_deg", Deg(s.min_wrist_rad)},
          {"min_elbow_deg", Deg(s.min_elbow_rad)},
          {"min_shoulder_radius_mm", s.min_shoulder_mm},
          {"max_joint_speed_ratio", s.max_speed_ratio},
          {"max_joint_step_deg", Deg(s.max_joint_step_rad)},
          {"max_step_joint", s.max_step_joint + 1},
          {"max_step_index", s.max_step_index},
          {"min_part_clearance_mm", s.min_part_clearance_mm}};
}

api::JobMode PlanJobMode() {
  api::JobMode mode;
  // Planning is recomputed from the request in a second or two: nothing to
  // resume.
  mode.resumable = false;
  mode.admit = [](api::Validator& v, const nlohmann::json& request,
                  const api::ApiContext& context) {
    api::JobAdmission admission;
    // A weld part's plan takes other blocks (api::ParseWeldPlanRequest);
    // the raster spec's decoder reports a missing or wrong part_id.
    const nlohmann::json* id_json = v.Find("/part_id", false);
    if (id_json && id_json->is_string()) {
      const std::string id = id_json->get<std::string>();
      if (auto weld = WeldPlanBody(context.database(), id, request)) {
        // A weld plan is stored as it was sent: its blocks are decoded by
        // api::ParseWeldPlanRequest, which has no canonical encoding yet.
        v.RejectUnknown("",
                        {"mode", "part_id", "motion", "reparametrization",
                         "manipulator", "max_points", "singularity_margin_mm"});
        v.ThrowIfErrors();
        admission.part_id = id;
        auto plan = api::ParseWeldPlanRequest(
            *weld, context.limits.max_trajectory_points);
        auto points = welds::EstimatePointCount(
            plan.weld, plan.range.value_or(welds::DefaultWeldRange(plan.weld)),
            plan.motion);
        admission.estimate = {
            {"points", points}, {"ascan_bytes", 0}, {"cell_time_s", 0.0}};
        return admission;
      }
    }
    api::PlanJobSpec spec;
    const bool decoded = api::DecodeJobSpec(v, spec);
    if (spec.part_id.empty()) return admission;
    auto part = api::LoadPart(context.database(), spec.part_id);
    admission.part_id = spec.part_id;
    if (!api::CheckScanOnPart(v, spec.scan, *part) || !decoded)
      return admission;
    if (!AdmitCell(v, context.database(), spec.cell, spec.ultrasound, *part,
                   spec.part_id))
      return admission;
    auto estimate = api::EstimateAndCheck(spec, *part, ScanLimits(context));
    nlohmann::json json = api::EstimateJson(estimate);
    json["trajectory_bytes"] = storage::EstimateScanTrajectoryBytes(
        static_cast<size_t>(estimate.points + estimate.lead_points));
    CheckJobMemory(EstimateJobMemory(estimate, /*scan=*/false, 0, false),
                   context.limits.max_job_memory_bytes, json);
    admission.spec = api::EncodeJobSpec(spec);
    admission.estimate = std::move(json);
    return admission;
  };
  return mode;
}

namespace {
void RunWeldPlan(JobContext& context, const nlohmann::json& body) {
  welds::WeldPlanRequest request =
      api::ParseWeldPlanRequest(body, size_t{10} << 20);
  const welds::WeldPlan plan =
      InStage("planning", [&] { return welds::PlanWeld(request); });
  nlohmann::json result = api::WeldPlanJson(plan, request);
  const auto n = static_cast<int64_t>(plan.plan.size());
  nlohmann::json report = {
      {"feasible", true},
      {"manipulator", "rrpr"},
      {"points", n},
      {"arc_length_error", result.value("arc_length_error", nlohmann::json())},
      {"singularity", result.value("singularity", nlohmann::json())}};
  context.Progress(n, n);
  storage::Transaction tx(context.db());
  storage::ArtifactRepository artifacts(context.db());
  artifacts.Put(context.job().id, "weld_plan.json", "application/json",
                result.dump());
  artifacts.Put(context.job().id, "report.json", "application/json",
                report.dump());
  tx.Commit();
}
}  // namespace

void PlanPipeline::Run(JobContext& context) {
  context.SetState(storage::JobState::kPlanning);
  const nlohmann::json& stored = context.request();
  if (auto weld = WeldPlanBody(
          context.db(), stored.value("part_id", std::string()), stored)) {
    return RunWeldPlan(context, *weld);
  }
  PlanRasterScan(context, DecodeStoredJobSpec<api::PlanJobSpec>(stored),
                 /*report_progress=*/true);
}

namespace {

// Seconds spent in one step that runs in pieces.
class StepClock {
 public:
  template <typename F>
  void Time(F&& f) {
    const auto start = std::chrono::steady_clock::now();
    f();
    seconds_ +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
  }
  double seconds() const { return seconds_; }

 private:
  double seconds_ = 0;
};

}  // namespace

namespace {

/// The raster's points as the post-processing reads them (two lines at a
/// time), and the scan point a post-processed frame becomes: the same in
/// both passes over the path.
class RasterSource {
 public:
  RasterSource(const parts::Surface& surface, const api::ScanSpec& scan,
               const planning::RasterPath& raster)
      : points_(surface, scan.raster, raster),
        thickness_mm_(surface.wall_thickness_mm()),
        options_{.x_axis_constraint = scan.x_axis_constraint} {}

  std::size_t size() const { return points_.size(); }
  const planning::RasterPoint& operator[](std::size_t i) { return points_[i]; }

  /// Post-processes every point in order (the X-axis constraint), giving
  /// each one's scan point to `on_point`.
  planning::PostprocessSummary Postprocess(
      const std::function<void(std::size_t, const planning::PointFrame&)>&
          on_point) {
    return planning::PostprocessTrajectory(
        points_.size(),
        [&](std::size_t i) {
          const planning::RasterPoint& p = points_[i];
          return planning::CamPoint{Eigen::Vector3d(p.x_mm, p.y_mm, p.z_mm),
                                    Eigen::Vector3d(p.tx, p.ty, p.tz)};
        },
        options_, on_point);
  }

  /// The scan point of point `i` with its post-processed frame.
  void ToScanPoint(std::size_t i, const planning::PointFrame& frame,
                   cell::ScanPoint* sp) {
    const planning::RasterPoint& p = points_[i];
    sp->X_WP = Eigen::Isometry3d::Identity();
    sp->X_WP.linear() = frame.R_WP;
    sp->X_WP.translation() = frame.p_WP;
    sp->thickness_mm = thickness_mm_;
    sp->line = p.line;
    sp->u_mm = p.u_mm;
    sp->v_mm = p.v_mm;
  }

 private:
  planning::RasterPointReader points_;
  double thickness_mm_;
  planning::PostprocessOptions options_;
};

/// The cell's checks of a block of paired points, the first of them point
/// `first`: the trajectory's (reach, limits, singularities, collisions), the
/// obstacles' and the controllers' plan checks, whose first error is kept in
/// plan.motion_error (the job fails with it once the plan is stored).
void CheckBlockOnCell(ScanPlan& plan, cell::TrajectoryChecker& checker,
                      cell::ObstacleChecker& obstacles,
                      std::span<const cell::PairedPoint> block,
                      std::size_t first, double positioner_rad) {
  checker.Check(block);
  obstacles.Check(block, first);
  if (plan.motion_error) return;
  try {
    hw::CheckCellPlanPoints(plan.cell, block, first, positioner_rad);
  } catch (const utcell::InvalidArgument&) {
    plan.motion_error = std::current_exception();
  } catch (const utcell::Infeasible&) {
    plan.motion_error = std::current_exception();
  }
}

/// The cell's checks (a trajectory checker and the obstacles) of executed
/// setpoints added one at a time, a block of `block_points` checked at once;
/// the index of a violation is the setpoint's among those added.
class SetpointChecks {
 public:
  SetpointChecks(const cell::CellModel& cell,
                 const cell::DualTrajectory& header,
                 const cell::CheckOptions& options, std::size_t block_points)
      : trajectory_(cell, header, options),
        obstacles_(cell, options.min_clearance_mm),
        block_points_(block_points) {}

  void Add(cell::PairedPoint point) {
    block_.push_back(std::move(point));
    if (block_.size() == block_points_) CheckBlock();
  }

  /// Checks what is left, appends the violations to `into` with `prefix`
  /// before their messages, and returns how many setpoints were checked.
  std::size_t Finish(const std::string& prefix,
                     std::vector<cell::Violation>& into) {
    if (!block_.empty()) CheckBlock();
    std::vector<cell::Violation> found = trajectory_.Finish().violations;
    for (cell::Violation& v : obstacles_.Finish())
      found.push_back(std::move(v));
    for (cell::Violation& v : found) {
      v.message = prefix + v.message;
      into.push_back(std::move(v));
    }
    return checked_;
  }

 private:
  void CheckBlock() {
    trajectory_.Check(block_);
    obstacles_.Check(block_, checked_);
    checked_ += block_.size();
    block_.clear();
  }

  cell::TrajectoryChecker trajectory_;
  cell::ObstacleChecker obstacles_;
  std::size_t block_points_;
  std::vector<cell::PairedPoint> block_;
  std::size_t checked_ = 0;
};

/// The first pass: what the pairing takes from the whole path
/// (cell::PathPairing::Survey), and what the scan needs of the raster's
/// points beyond the frames (the triggers, the mid point).
planning::PostprocessSummary SurveyPath(RasterSource& points,
                                        cell::PathPairing& pairing,
                                        ScanPlan& plan) {
  const std::size_t n = points.size();
  plan.triggers.resize(n);
  cell::ScanPoint surveyed;
  const planning::PostprocessSummary summary =
      points.Postprocess([&](std::size_t i, const planning::PointFrame& frame) {
        points.ToScanPoint(i, frame, &surveyed);
        pairing.Survey(surveyed);
        plan.triggers[i] = points[i].trigger;
      });
  plan.mid_point = points[n / 2];
  return summary;
}

/// trajectory.bin written into a spill file beside the database, a block
/// of points at a time; a file that cannot be made or written fails the
/// planning stage naming it.
class TrajectorySpill {
 public:
  TrajectorySpill(const std::string& database_path,
                  const storage::ScanTrajectoryEncoder& encoder)
      : what_("the plan's trajectory.bin (" + std::to_string(encoder.size()) +
              " bytes)"),
        spill_(Open(database_path, what_)) {}

  const storage::ScanTrajectoryEncoder::Sink& sink() const { return sink_; }
  SpillFile& file() { return spill_; }

 private:
  static SpillFile Open(const std::string& database_path,
                        const std::string& what) {
    try {
      return SpillFile(SpillDirectoryFor(database_path));
    } catch (const std::system_error& e) {
      throw SpillError("planning", what, e);
    }
  }

  std::string what_;
  SpillFile spill_;
  storage::ScanTrajectoryEncoder::Sink sink_ = [this](std::uint64_t offset,
                                                      std::string_view bytes) {
    try {
      spill_.WriteAt(offset, std::as_bytes(std::span<const char>(bytes)));
    } catch (const std::system_error& e) {
      throw SpillError("planning", what_, e);
    }
  };
};

/// What the second pass found, and the time of its steps summed over its
/// blocks (`wait`: the post-processing's waits for a free block while the
/// checks and encoding of earlier blocks ran on the other core).
struct SecondPass {
  cell::FeasibilityReport checks;
  StepClock pair, check, encode, wait;
};

/// The second pass, a block of `block_points` at a time: post-process again,
/// pair and solve both arms, check (the cell's checks, and the controllers'
/// into plan.motion_error), and encode into trajectory.bin's sections.
/// Reports progress (with `report_progress`) and looks at stop requests
/// after each block. With two cores (`overlap`) the post-processing and
/// pairing of a block run on a thread of their own while the checks, the
/// master's path and the encoding of the block before run on this one (with
/// the helpers of `cores`, which either side's tasks keep busy): each of the
/// two sees the
/// blocks in order as in one thread, so the results are the same bit for
/// bit. `cores` runs the checks' collisions (and the pairing its two arms):
/// the pass's helpers, started once.
SecondPass PairCheckAndEncode(JobContext& context, RasterSource& points,
                              cell::PathPairing& pairing, ScanPlan& plan,
                              storage::ScanTrajectoryEncoder& encoder,
                              const storage::ScanTrajectoryEncoder::Sink& sink,
                              bool report_progress, std::size_t block_points,
                              bool overlap, const ProgramMotion* motion,
                              const Parallelism& cores) {
  const std::size_t n = points.size();
  const cell::CheckOptions check_options{
      .speed_mm_per_s = plan.spec.scan.speed_mm_per_s,
      .min_clearance_mm = plan.cell.clearance_mm,
      .parallel = cores};
  SecondPass pass;
  std::optional<cell::TrajectoryChecker> checker;
  cell::ObstacleChecker obstacles(plan.cell, check_options.min_clearance_mm);
  block_points = std::max<std::size_t>(block_points, 1);
  std::size_t done = 0;
  double theta0 = 0;
  // Pairs and solves a block whose first point is `first` (in order: the
  // arms' configurations continue from block to block); with uploaded
  // programs, their joints replace the IK's.
  const auto solve = [&](std::vector<cell::PairedPoint>& block,
                         std::size_t first) {
    pass.pair.Time([&] {
      pairing.Solve(block);
      if (motion) motion->Apply(block, first);
    });
  };
  // Encodes a solved block into trajectory.bin's sections (in order: the
  // first is point `first`).
  const auto encode = [&](const std::vector<cell::PairedPoint>& block,
                          std::size_t first) {
    pass.encode.Time(
        [&] { encoder.WriteBlock(pairing.header(), first, block, sink); });
  };
  // Checks a solved block and encodes it (in order: the checks'
  // accumulators, the controllers' state and the encoder's continue from
  // block to block). The encoding, after `beside` (the master's path, when
  // given), is a task of its own beside the checks on `cores`: both only read
  // the block, and each keeps its own state, so a helper takes it while this
  // thread checks.
  const auto check_and_encode = [&](std::vector<cell::PairedPoint>& block,
                                    const std::function<void()>& beside) {
    cores.Run(2, [&](std::size_t k) {
      if (k == 0) {
        pass.check.Time([&] {
          if (!checker)
            checker.emplace(plan.cell, pairing.header(), check_options);
          if (done == 0) theta0 = block.front().positioner_rad;
          CheckBlockOnCell(plan, *checker, obstacles, block, done, theta0);
        });
      } else {
        if (beside) beside();
        encode(block, done);
      }
    });
    done += block.size();
    block.clear();
    if (report_progress)
      context.Progress(static_cast<int64_t>(done), static_cast<int64_t>(n));
    if (context.ShouldStop()) throw Stopped();
  };
  // The master's path per surface path (hw::MasterPathPerSurfaceMm, which
  // the cell's set-up would otherwise compute from the stored points), fed
  // the points as the cell will read them back (acquiring where they
  // trigger), beside the checks of the block (check_and_encode): the
  // post-processing and solving thread has work enough.
  std::shared_ptr<hw::MasterPathRatio> master_path;
  std::size_t followed = 0;
  const auto follow_master = [&](const std::vector<cell::PairedPoint>& block) {
    if (block.empty()) return;
    if (!master_path)
      master_path = std::make_shared<hw::MasterPathRatio>(
          hw::CellMotion(plan.cell, block.front().positioner_rad,
                         plan.spec.scan.speed_mm_per_s));
    for (const cell::PairedPoint& pp : block) {
      hw::PlannedPoint p =
          hw::PlannedPointOf(plan.cell, pp.master.q, pp.slave.q, pp.point.line,
                             pp.point.u_mm, pp.point.v_mm, pp.positioner_rad);
      p.acquire = p.acquire && plan.triggers[followed++];
      master_path->Next(p);
    }
  };
  // Two blocks: one post-processed and solved while the other is checked.
  std::vector<std::vector<cell::PairedPoint>> blocks(overlap ? 2 : 1);
  const auto post_process = [&](std::vector<cell::PairedPoint>** block,
                                const std::function<void()>& full) {
    (*block)->reserve(std::min(block_points, n));
    points.Postprocess([&](std::size_t i, const planning::PointFrame& frame) {
      (*block)->emplace_back();
      points.ToScanPoint(i, frame, &(*block)->back().point);
      if ((*block)->size() == block_points) full();
    });
    if (!(*block)->empty()) full();
  };
  const bool piped =
      overlap && RunPiped(
                     CoresParallelism(), blocks.size(),
                     [&](BlockPipe& pipe) {
                       std::size_t slot = pipe.Acquire();
                       std::vector<cell::PairedPoint>* block = &blocks[slot];
                       std::size_t solved = 0;
                       post_process(&block, [&] {
                         solve(*block, solved);
                         solved += block->size();
                         pipe.Publish(slot);
                         pass.wait.Time([&] { slot = pipe.Acquire(); });
                         block = &blocks[slot];
                         block->reserve(std::min(block_points, n));
                       });
                     },
                     [&](BlockPipe& pipe) {
                       std::size_t slot = 0;
                       while (pipe.Next(&slot)) {
                         check_and_encode(blocks[slot],
                                          [&] { follow_master(blocks[slot]); });
                         pipe.Release(slot);
                       }
                     });
  if (piped && followed == n) plan.master_path = std::move(master_path);
  if (!piped) {
    std::vector<cell::PairedPoint>* block = &blocks.front();
    block->clear();
    post_process(&block, [&] {
      solve(*block, done);
      check_and_encode(*block, nullptr);
    });
  }
  pass.checks = checker->Finish();
  for (cell::Violation& v : obstacles.Finish())
    pass.checks.violations.push_back(std::move(v));
  return pass;
}

/// What report.json's "motion" says of the programs as the controllers
/// execute them at the cell's cycle.
void AddExecution(const hw::ExecutedPrograms& x, double cycle_ms,
                  nlohmann::json& motion) {
  motion["max_movel_off_mm"] = x.max_line_off_mm;
  motion["setpoints"] = x.waypoints.size();
  motion["cycle_ms"] = cycle_ms;
  motion["duration_s"] = x.duration_s;
  motion["holds"] = x.holds;
  motion["max_hold_s"] = x.max_hold_s;
}

/// report.json without its timings.
nlohmann::json PlanReport(const ScanPlan& plan,
                          const planning::PostprocessSummary& summary,
                          const cell::FeasibilityReport& checks) {
  const cell::CellModel& model = plan.cell;
  const api::ScanSpec& scan = plan.spec.scan;
  nlohmann::json violations = nlohmann::json::array();
  for (const auto& v : checks.violations)
    violations.push_back(ViolationJson(v));
  nlohmann::json report = {
      {"feasible", checks.feasible()},
      {"points", plan.points},
      {"lines", plan.raster.lines.size()},
      {"surface", scan.surface},
      {"cell",
       {{"preset", model.preset},
        {"master", model.master.name},
        {"slave", model.slave.name},
        {"master_tool", std::string(cell::ToString(model.master_tool_kind))},
        {"water_path_mm", plan.water_path_mm}}},
      {"postprocess",
       {{"x_axis_constraint", scan.x_axis_constraint},
        {"fallback_count", summary.fallback_count},
        {"euler_singular_count", summary.euler_singular_count}}},
      {"checks", violations},
      {"min_clearance_mm", checks.min_clearance_mm},
      {"min_clearance_index", checks.min_clearance_index},
      {"min_clearance_pair", checks.min_clearance_pair},
      {"master", StatsJson(checks.master)},
      {"slave", StatsJson(checks.slave)}};
  // A stored cell's id and the version the job ran with (the preset's
  // report is as it was).
  if (!plan.spec.cell.id.empty()) {
    report["cell"]["id"] = plan.spec.cell.id;
    report["cell"]["version"] = plan.spec.cell.version.value_or(0);
    report["cell"]["cycle_ms"] = model.cycle_ms;
  }
  return report;
}

/// Stores trajectory.bin from its spill file and report.json, with the
/// steps' timings, in one transaction that holds the write lock for the copy
/// alone, not for the pairing and checks. The spill file is copied in
/// pieces, in order (the etag hashes it as it goes). With `defer_checkpoint`
/// the commit leaves the WAL's checkpoint to the caller.
void StorePlan(JobContext& context, SpillFile& spill,
               const storage::ScanTrajectoryEncoder& encoder,
               nlohmann::json report, StepTimer& timer, const SecondPass& pass,
               bool defer_checkpoint) {
  std::optional<storage::DeferredCheckpoint> defer;
  if (defer_checkpoint) defer.emplace(context.db());
  storage::Transaction tx(context.db());
  storage::ArtifactRepository artifacts(context.db());
  if (spill.size() != encoder.size())
    throw std::logic_error("trajectory.bin: " + std::to_string(spill.size()) +
                           " bytes spilled of " +
                           std::to_string(encoder.size()));
  PutFromSpill(artifacts, context.job().id, "trajectory.bin",
               "application/octet-stream", spill);
  timer.Step("store");
  // The second pass's steps, summed over its blocks: post-processing (the
  // rest of the pass), pairing and IK, checks, encoding into the spill file.
  nlohmann::json timing = timer.json();
  timing["pair_and_solve"] = pass.pair.seconds();
  timing["cell_checks"] = pass.check.seconds();
  timing["encode"] = pass.encode.seconds();
  // With the steps overlapped on two cores (pass.wait > 0), the rest of
  // the post-processing's thread: its time less the pairing and its waits
  // (the checking thread encodes).
  timing["postprocess_again"] =
      pass.wait.seconds() > 0
          ? timing["second_pass"].get<double>() - pass.pair.seconds() -
                pass.wait.seconds()
          : timing["second_pass"].get<double>() - pass.pair.seconds() -
                pass.check.seconds() - pass.encode.seconds();
  report["timing_s"] = timing;
  artifacts.Put(context.job().id, "report.json", "application/json",
                report.dump());
  tx.Commit();
}

/// The plan of a scan on the programs' own points ("motion": {"points":
/// "program"}, docs/programs.md): the programs' targets are the plan's
/// points (ProgramMotion::OwnPoints: (u, v) projected, lines from the gate,
/// the probes checked coaxial at their water paths), checked on the cell a
/// block at a time and encoded into trajectory.bin as a raster's; then
/// executed with VAL3's motion, the board's triggers marked on the executed
/// path every sampling pitch of the request while the gate is high
/// (ProgramMotion::MarkRecords). The part stays at the angle the pairing
/// would give the request's raster (a turning positioner is refused).
void PlanOnProgramPoints(JobContext& context, ScanPlan& plan,
                         const ProgramMotion& motion, bool report_progress,
                         std::size_t block_points, StepTimer& timer,
                         bool defer_checkpoint,
                         const std::string& motion_program_id) {
  const api::ScanSpec& scan = plan.spec.scan;
  if (plan.cell.positioner.track_each_point)
    throw StageError("planning",
                     "a scan on the programs' own points needs a positioner "
                     "that holds the part still (this cell's turns it with "
                     "each point)",
                     {{"pointer", "/motion/points"}});
  const std::size_t n = motion.points();
  const planning::UvRegion& r = plan.raster.region_mm;
  const double positioner_rad =
      cell::PositionerAngleFor(plan.cell,
                               plan.surface
                                   ->Evaluate(0.5 * (r.u_min_mm + r.u_max_mm),
                                              0.5 * (r.v_min_mm + r.v_max_mm))
                                   .n_W,
                               0.0);
  // The raster of the request gives its pitches only.
  plan.raster = {};
  plan.points = n;
  plan.triggers = motion.gates();
  cell::DualTrajectory header;
  header.master_water_path_mm = plan.water_path_mm;
  header.slave_water_path_mm = plan.water_path_mm;
  // The programs' moves may be far apart (a line as one movel): no bound on
  // a joint's change between two of them; the controllers check every
  // joint's speed at each setpoint they execute (hw::ExecutedPointSource).
  const cell::CheckOptions check_options{
      .speed_mm_per_s = scan.speed_mm_per_s,
      .max_joint_step_rad = std::numeric_limits<double>::infinity(),
      .min_clearance_mm = plan.cell.clearance_mm,
      .parallel = CoresParallelism()};
  storage::ScanTrajectoryEncoder encoder(
      scan.surface, plan.cell,
      {{"x_axis_constraint", scan.x_axis_constraint},
       {"lines", motion.lines()},
       {"euler_singular_count", 0}},
      n);
  TrajectorySpill spill(context.db().filename(), encoder);
  encoder.WriteFixed(spill.sink());
  SecondPass pass;
  std::optional<cell::TrajectoryChecker> checker;
  cell::ObstacleChecker obstacles(plan.cell, check_options.min_clearance_mm);
  std::shared_ptr<hw::MasterPathRatio> master_path;
  std::vector<cell::PairedPoint> block;
  block_points = std::max<std::size_t>(block_points, 1);
  for (std::size_t done = 0; done < n; done += block.size()) {
    block.resize(std::min(block_points, n - done));
    pass.pair.Time([&] {
      motion.OwnPoints(*plan.surface, positioner_rad, plan.water_path_mm, done,
                       block);
    });
    if (done == 0) {
      header.master_config = block.front().master.config;
      header.slave_config = block.front().slave.config;
      // The slave's roll about the probe axis as the programs hold it, so
      // that the header's tool poses are the programs' (cell::ProbePoses).
      const Eigen::Isometry3d X_WS =
          cell::PartPlacement(plan.cell, positioner_rad).inverse() *
          plan.cell.X_CS *
          kinematics::ForwardKinematics(plan.cell.slave,
                                        block.front().slave.q) *
          plan.cell.slave_tool.X_FT;
      const Eigen::Matrix3d m =
          (block.front().point.X_WP.linear() *
           Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitX()))
              .transpose() *
          X_WS.linear();
      header.slave_roll_rad = std::atan2(m(1, 0), m(0, 0));
      checker.emplace(plan.cell, header, check_options);
      master_path = std::make_shared<hw::MasterPathRatio>(
          hw::CellMotion(plan.cell, positioner_rad, scan.speed_mm_per_s));
    }
    pass.check.Time([&] {
      CheckBlockOnCell(plan, *checker, obstacles, block, done, positioner_rad);
    });
    for (std::size_t k = 0; k < block.size(); ++k) {
      const cell::PairedPoint& pp = block[k];
      if (done + k == n / 2) {
        // The acoustic set-up's wall (as a raster's middle point).
        const Eigen::Vector3d& o = pp.point.X_WP.translation();
        const Eigen::Vector3d z = pp.point.X_WP.linear().col(2);
        plan.mid_point = {o.x(),         o.y(),
                          o.z(),         z.x(),
                          z.y(),         z.z(),
                          pp.point.u_mm, pp.point.v_mm,
                          pp.point.line, plan.triggers[n / 2]};
      }
      hw::PlannedPoint p =
          hw::PlannedPointOf(plan.cell, pp.master.q, pp.slave.q, pp.point.line,
                             pp.point.u_mm, pp.point.v_mm, pp.positioner_rad);
      p.acquire = p.acquire && plan.triggers[done + k];
      master_path->Next(p);
    }
    pass.encode.Time(
        [&] { encoder.WriteBlock(header, done, block, spill.sink()); });
    if (report_progress)
      context.Progress(static_cast<int64_t>(done + block.size()),
                       static_cast<int64_t>(n));
    if (context.ShouldStop()) throw Stopped();
  }
  pass.checks = checker->Finish();
  for (cell::Violation& v : obstacles.Finish())
    pass.checks.violations.push_back(std::move(v));
  plan.master_path = master_path;
  timer.Step("second_pass");
  nlohmann::json report =
      PlanReport(plan, planning::PostprocessSummary{}, pass.checks);
  report["lines"] = motion.lines();
  report["motion"] = {{"type", "val3"},
                      {"program_id", motion_program_id},
                      {"points", n},
                      {"own_points", true}};
  if (pass.checks.feasible()) {
    hw::ExecutedPrograms x = motion.Execute(plan.cell.cycle_ms / 1000.0,
                                            hw::MotionLimits{}.accel_mm_per_s2);
    // The board's increment: the request's sampling pitch on the surface,
    // as master TCP path (CellConfig's).
    const double increment =
        ActualSamplingPitchMm(plan) *
        InStage("planning", [&] { return master_path->Ratio(); });
    const std::uint64_t expected =
        motion.MarkRecords(x, increment, positioner_rad);
    AddExecution(x, plan.cell.cycle_ms, report["motion"]);
    report["motion"]["records_expected"] = expected;
    // The cell's checks at every trigger (between the programs' points):
    // reach, limits, singularities, collisions, obstacles; a joint's speed
    // and steps are the controllers' (checked at every setpoint).
    pass.check.Time([&] {
      cell::CheckOptions at_triggers = check_options;
      at_triggers.max_speed_ratio = std::numeric_limits<double>::infinity();
      SetpointChecks triggers(plan.cell, header, at_triggers, block_points);
      // The moves between the triggers (lead-ins, line changes, movej): the
      // solids' clearances at the setpoints, one wherever a joint of either
      // arm has turned kSweepStepRad since the last one checked (about 2 mm
      // at a 1.2 m reach: a small part of the 25 mm clearance), and at each
      // move's end. Reach, limits and speeds there are the controllers'
      // (checked at every setpoint), and a movej may pass near a singular
      // pose, which a joint move does not mind: only collisions here.
      constexpr double kSweepStepRad = 0.002;
      cell::CheckOptions sweep_options = at_triggers;
      sweep_options.joint_limit_margin_rad = 0.0;
      sweep_options.wrist_margin_rad = 0.0;
      sweep_options.elbow_margin_rad = 0.0;
      sweep_options.shoulder_margin_mm = 0.0;
      SetpointChecks between(plan.cell, header, sweep_options, block_points);
      const hw::ExecutedWaypoint* last_checked = nullptr;
      const auto turned_since = [&](const hw::ExecutedWaypoint& w) {
        return last_checked == nullptr ||
               (w.q_master - last_checked->q_master).cwiseAbs().maxCoeff() >=
                   kSweepStepRad ||
               (w.q_slave - last_checked->q_slave).cwiseAbs().maxCoeff() >=
                   kSweepStepRad;
      };
      for (std::size_t i = 0; i < x.waypoints.size(); ++i) {
        const hw::ExecutedWaypoint& w = x.waypoints[i];
        const bool move_end =
            i + 1 == x.waypoints.size() || x.waypoints[i + 1].move != w.move;
        if (w.records == 0 && !move_end && !turned_since(w)) continue;
        (w.records != 0 ? triggers : between)
            .Add(motion.AtSetpoint(*plan.surface, positioner_rad, w));
        last_checked = &w;
      }
      report["motion"]["checked_triggers"] = triggers.Finish(
          "at the triggers (index: the record's): ", pass.checks.violations);
      report["motion"]["checked_setpoints_between"] = between.Finish(
          "on the moves between the triggers (index: the setpoint "
          "checked's): ",
          pass.checks.violations);
    });
    report["checks"] = nlohmann::json::array();
    for (const auto& v : pass.checks.violations)
      report["checks"].push_back(ViolationJson(v));
    report["feasible"] = pass.checks.feasible();
    plan.executed = std::make_shared<const hw::ExecutedPrograms>(std::move(x));
  }
  StorePlan(context, spill.file(), encoder, std::move(report), timer, pass,
            defer_checkpoint);
  if (!pass.checks.feasible()) {
    const cell::Violation& first = pass.checks.violations.front();
    throw StageError("cell", first.message,
                     {{"violation", ViolationJson(first)},
                      {"violations", pass.checks.violations.size()}});
  }
}

}  // namespace

ScanPlan PlanRasterScan(JobContext& context, const api::PlanJobSpec& spec,
                        bool report_progress, bool defer_checkpoint,
                        std::size_t block_points, bool overlap,
                        const std::string& motion_program_id,
                        bool motion_own_points) {
  StepTimer timer;
  ScanPlan plan;
  // The part as it is now: parts are not changed once stored, and one a
  // job uses cannot be deleted (409), so it is the part the job was admitted
  // on.
  plan.part = api::LoadPart(context.db(), spec.part_id);
  plan.spec = spec;
  const api::ScanSpec& scan = plan.spec.scan;
  const parts::Surface& surface = plan.part->GetSurface(scan.surface);
  plan.surface = &surface;
  // The lines alone: the points are sampled a line at a time as the
  // post-processing reads them, so they are never all in memory.
  plan.raster = planning::PlanRasterLines(surface, scan.raster);
  RasterSource points(surface, scan, plan.raster);
  const std::size_t n = points.size();
  plan.points = n;
  timer.Step("raster");
  if (report_progress) context.Progress(0, static_cast<int64_t>(n));
  if (context.ShouldStop()) throw Stopped();

  // The cell the probes are paired in; the two arms' IK passes and the
  // collision checks run on the cores.
  const std::optional<cell::PartDimensions> dims =
      CellPartDimensions(*plan.part);
  if (!dims) {
    throw StageError("cell",
                     "a cell has no fixture for a " +
                         std::string(parts::ShapeTypeName(plan.part->shape())) +
                         " part");
  }
  plan.cell = JobCell(context.db(), spec.cell, *dims, spec.part_id);
  plan.water_path_mm = WaterPathMm(spec.ultrasound);
  if (!motion_program_id.empty() && motion_own_points) {
    // The programs' own points (not the raster's): planned from them.
    const ProgramMotion motion(context.db(), motion_program_id, plan.cell);
    PlanOnProgramPoints(context, plan, motion, report_progress, block_points,
                        timer, defer_checkpoint, motion_program_id);
    return plan;
  }
  // The helpers of the pairing's two arms and of the checks' collisions,
  // started once for both passes (not a thread per block): the solving and
  // the checking threads of the second pass share them, and each runs its
  // own tasks that no helper has started.
  HelperPool helpers(CoresParallelism().width - 1);
  const Parallelism cores = helpers.parallelism();
  cell::PathPairing pairing(plan.cell, n,
                            {.slave_water_path_mm = plan.water_path_mm,
                             .master_water_path_mm = plan.water_path_mm,
                             .parallel = cores});
  const planning::PostprocessSummary summary =
      SurveyPath(points, pairing, plan);
  timer.Step("postprocess");
  if (context.ShouldStop()) throw Stopped();
  std::optional<ProgramMotion> motion;
  if (!motion_program_id.empty()) {
    motion.emplace(context.db(), motion_program_id, plan.cell);
    motion->CheckPlan(plan.triggers);
  }

  storage::ScanTrajectoryEncoder encoder(
      scan.surface, plan.cell,
      {{"x_axis_constraint", scan.x_axis_constraint},
       {"lines", plan.raster.lines.size()},
       {"euler_singular_count", summary.euler_singular_count}},
      n);
  TrajectorySpill spill(context.db().filename(), encoder);
  encoder.WriteFixed(spill.sink());
  const SecondPass pass = PairCheckAndEncode(
      context, points, pairing, plan, encoder, spill.sink(), report_progress,
      block_points, overlap, motion ? &*motion : nullptr, cores);
  timer.Step("second_pass");
  nlohmann::json report = PlanReport(plan, summary, pass.checks);
  // Where the joints came from, when not from the raster's IK (a raster
  // scan's report is as it was).
  if (motion) {
    report["motion"] = {{"type", "val3"},
                        {"program_id", motion_program_id},
                        {"points", motion->points()}};
    if (pass.checks.feasible()) {
      // The programs as the controllers execute them (VAL3's motion at the
      // cell's cycle), for the acquisition; a plan that failed a check is
      // not executed.
      plan.executed =
          std::make_shared<const hw::ExecutedPrograms>(motion->Execute(
              plan.cell.cycle_ms / 1000.0, hw::MotionLimits{}.accel_mm_per_s2));
      const hw::ExecutedPrograms& x = *plan.executed;
      AddExecution(x, plan.cell.cycle_ms, report["motion"]);
    }
  }
  StorePlan(context, spill.file(), encoder, std::move(report), timer, pass,
            defer_checkpoint);
  if (!pass.checks.feasible()) {
    // The plan is kept for inspection, but it must not go to the controllers.
    const cell::Violation& first = pass.checks.violations.front();
    throw StageError("cell", first.message,
                     {{"violation", ViolationJson(first)},
                      {"violations", pass.checks.violations.size()}});
  }
  return plan;
}

}  // namespace utcell::jobs
