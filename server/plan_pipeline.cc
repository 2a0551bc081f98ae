#include "server/plan_pipeline.h"

#include <algorithm>
#include <cassert>
#include <chrono>
#include <cstdint>
#include <iterator>
#include <optional>

#include "api/part_json.h"
#include "api/scan_json.h"
#include "api/trajectory_codec.h"
#include "api/weld_routes.h"
#include "engine/cell/cell.h"
#include "engine/cell/checks.h"
#include "engine/cell/pairing.h"
#include "engine/planning/postprocess.h"
#include "engine/ultrasound/beam.h"
#include "engine/ultrasound/materials.h"
#include "engine/welds/trajectory.h"
#include "server/parallel.h"
#include "server/scan_pipeline.h"
#include "storage/artifact_repository.h"
#include "storage/part_repository.h"

namespace utcell::server {

planning::EstimateLimits ScanLimits(const api::ApiContext& context) {
  return {
      .max_points = static_cast<int64_t>(context.limits.max_scan_points),
      .max_ascan_bytes = static_cast<int64_t>(context.limits.max_ascan_bytes)};
}

void ValidateCellAndUltrasound(api::Validator& v) {
  if (v.Object("/cell", false)) {
    v.RejectUnknown("/cell", {"preset", "master_tool"});
    v.Enum("/cell/preset", {"dual_staubli"}, false);
    v.Enum("/cell/master_tool", {"extension_arm", "probe"}, false);
  }
  if (v.Object("/ultrasound", false)) {
    v.RejectUnknown("/ultrasound", {"probe", "water_path_mm", "gain_db",
                                    "sample_rate_mhz", "record_length_us"});
    if (v.Object("/ultrasound/probe", false)) {
      v.RejectUnknown("/ultrasound/probe",
                      {"frequency_mhz", "element_diameter_mm", "bandwidth"});
      v.Number("/ultrasound/probe/frequency_mhz", {.min = 0.1, .max = 50},
               false);
      v.Number("/ultrasound/probe/element_diameter_mm", {.min = 1, .max = 100},
               false);
      v.Number("/ultrasound/probe/bandwidth", {.max = 2, .exclusive_min = 0},
               false);
    }
    // The receiver gain range of the pulser-receiver (5077PR class).
    v.Number("/ultrasound/gain_db", {.min = -20, .max = 100}, false);
    const nlohmann::json* path = v.Find("/ultrasound/water_path_mm", false);
    if (path && !(path->is_string() && *path == "optimal")) {
      v.Number("/ultrasound/water_path_mm", {.max = 500, .exclusive_min = 0});
    }
  }
}

namespace {

/// The cell preset's view of the part: plates, boxes and tubes (the shapes the
/// dual_staubli cell has fixtures and a positioner for).
cell::PartDimensions CellDimensions(const parts::Part& part) {
  cell::PartDimensions d;
  if (auto* plate = std::get_if<parts::PlateShape>(&part.shape())) {
    d.kind = cell::PartKind::kPlate;
    d.length_mm = plate->length_mm;
    d.width_mm = plate->width_mm;
    d.thickness_mm = plate->thickness_mm;
  } else if (auto* box =
                 std::get_if<parts::SemiEnclosedBoxShape>(&part.shape())) {
    d.kind = cell::PartKind::kSemiEnclosedBox;
    d.length_mm = box->length_mm;
    d.width_mm = box->width_mm;
    d.height_mm = box->height_mm;
    d.thickness_mm = box->thickness_mm;
  } else if (auto* tube = std::get_if<parts::TubeShape>(&part.shape())) {
    d.kind = cell::PartKind::kTube;
    d.outer_diameter_mm = tube->outer_diameter_mm;
    d.thickness_mm = tube->thickness_mm;
    d.length_mm = tube->length_mm;
    d.open_ends = tube->open_ends;
  } else {
    throw StageError(
        "cell",
        "the dual_staubli cell has fixtures for plates, semi-enclosed boxes "
        "and tubes only; mesh parts cannot be placed in it yet");
  }
  return d;
}

}  // namespace

double WaterPathMm(const nlohmann::json& request) {
  const nlohmann::json us =
      request.value("ultrasound", nlohmann::json::object());
  const nlohmann::json path =
      us.value("water_path_mm", nlohmann::json("optimal"));
  if (path.is_number()) return path.get<double>();
  const nlohmann::json probe = us.value("probe", nlohmann::json::object());
  ultrasound::Probe p{probe.value("frequency_mhz", 2.25),
                      probe.value("element_diameter_mm", 12.7)};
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

}  // namespace

api::JobMode PlanJobMode() {
  api::JobMode mode;
  // Planning is recomputed from the request in a second or two: nothing to
  // resume.
  mode.resumable = false;
  mode.validate = [](api::Validator& v, const nlohmann::json& request,
                     const api::ApiContext& context, std::string* part_id) {
    auto id = v.String("/part_id");
    if (id) {
      if (auto weld = WeldPlanBody(context.database(), *id, request)) {
        v.RejectUnknown("",
                        {"mode", "part_id", "motion", "reparametrization",
                         "manipulator", "max_points", "singularity_margin_mm"});
        v.ThrowIfErrors();
        *part_id = *id;
        auto plan = api::ParseWeldPlanRequest(
            *weld, context.limits.max_trajectory_points);
        auto points = welds::EstimatePointCount(
            plan.weld, plan.range.value_or(welds::DefaultWeldRange(plan.weld)),
            plan.motion);
        return nlohmann::json{
            {"points", points}, {"ascan_bytes", 0}, {"cell_time_s", 0.0}};
      }
    }
    v.RejectUnknown(
        "", {"mode", "part_id", "scan", "cell", "ultrasound", "emulation"});
    ValidateCellAndUltrasound(v);
    if (!id) return nlohmann::json::object();
    auto part = api::LoadPart(context.database(), *id);
    *part_id = *id;
    auto scan = api::DecodeScan(v, request, *part);
    if (!scan) return nlohmann::json::object();
    auto estimate = api::EstimateAndCheck(*scan, *part, ScanLimits(context));
    nlohmann::json json = api::EstimateJson(estimate);
    CheckJobMemory(EstimateJobMemory(estimate, /*scan=*/false, 0, false),
                   context.limits.max_job_memory_bytes, json);
    return json;
  };
  return mode;
}

namespace {
void RunWeldPlan(JobContext& context, const nlohmann::json& body) {
  welds::WeldPlanRequest request =
      api::ParseWeldPlanRequest(body, size_t{10} << 20);
  welds::WeldPlan plan;
  try {
    plan = welds::PlanWeld(request);
  } catch (const utcell::Infeasible& e) {
    throw StageError("planning", e.what(), {{"field", e.field()}});
  }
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
  const nlohmann::json& request = context.request();
  if (auto weld = WeldPlanBody(
          context.db(), request.at("part_id").get<std::string>(), request)) {
    return RunWeldPlan(context, *weld);
  }
  PlanRasterScan(context, /*report_progress=*/true);
}

namespace {

constexpr cell::Robot kRobots[] = {cell::Robot::kMaster, cell::Robot::kSlave};
constexpr size_t kPoseBytes = 12 * sizeof(double);
constexpr size_t kJointBytes = 6 * sizeof(double);

// The JSON header of api/trajectory_codec.cc for a scan plan.
std::string TrajectoryHeader(const ScanPlan& plan, const nlohmann::json& meta) {
  // A scan plan always carries the positioner angles and each robot's tool
  // poses (WriteScanTrajectory), flagged for the decoder.
  nlohmann::json header = {
      {"surface", plan.scan.surface}, {"meta", meta}, {"positioner", true}};
  nlohmann::json robots = nlohmann::json::array();
  for (const cell::Robot r : kRobots) {
    const bool master = r == cell::Robot::kMaster;
    robots.push_back(
        {{"role", master ? "master" : "slave"},
         {"model", master ? plan.cell.master.name : plan.cell.slave.name},
         {"tool_poses", true}});
  }
  header["robots"] = robots;
  return header.dump();
}

size_t TrajectorySize(size_t head_bytes, size_t n) {
  return 8 + 8 + head_bytes + 8 +
         n * (sizeof(int32_t) + 2 * sizeof(double) + kPoseBytes +
              sizeof(double)) +
         std::size(kRobots) * (2 * kPoseBytes + n * (kJointBytes + kPoseBytes));
}

// Collects the bytes into pieces of about `piece_bytes` for the sink.
class PieceWriter {
 public:
  PieceWriter(const TrajectorySink& sink, size_t piece_bytes)
      : sink_(sink), piece_bytes_(std::max<size_t>(piece_bytes, 1)) {
    buffer_.reserve(piece_bytes_ + kPoseBytes);
  }
  template <typename T>
  void Put(const T& value) {
    buffer_.append(reinterpret_cast<const char*>(&value), sizeof(T));
    if (buffer_.size() >= piece_bytes_) Flush();
  }
  void Put(std::string_view bytes) {
    buffer_.append(bytes);
    if (buffer_.size() >= piece_bytes_) Flush();
  }
  // api/trajectory_codec.cc's pose layout: the top 3 × 4 of the matrix, row
  // by row.
  void PutPose(const Eigen::Isometry3d& X) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) {
        const double x = X.matrix()(i, j);
        buffer_.append(reinterpret_cast<const char*>(&x), sizeof x);
      }
    }
    if (buffer_.size() >= piece_bytes_) Flush();
  }
  void Flush() {
    if (buffer_.empty()) return;
    written_ += buffer_.size();
    sink_(buffer_);
    buffer_.clear();
  }
  size_t written() const { return written_ + buffer_.size(); }

 private:
  const TrajectorySink& sink_;
  size_t piece_bytes_;
  std::string buffer_;
  size_t written_ = 0;
};

}  // namespace

size_t ScanTrajectorySize(const ScanPlan& plan, const nlohmann::json& meta) {
  return TrajectorySize(TrajectoryHeader(plan, meta).size(),
                        plan.dual.points.size());
}

size_t WriteScanTrajectory(const ScanPlan& plan, const nlohmann::json& meta,
                           const TrajectorySink& sink, size_t piece_bytes) {
  const cell::DualTrajectory& dual = plan.dual;
  const cell::CellModel& model = plan.cell;
  const auto& points = dual.points;
  const uint64_t n = points.size();
  const std::string head = TrajectoryHeader(plan, meta);
  PieceWriter out(sink, piece_bytes);
  out.Put(std::string_view("UTTRJ001", 8));
  out.Put(static_cast<uint64_t>(head.size()));
  out.Put(std::string_view(head));
  out.Put(n);
  for (const cell::PairedPoint& pp : points) {
    out.Put(static_cast<int32_t>(pp.point.line));
    out.Put(pp.point.u_mm);
    out.Put(pp.point.v_mm);
    out.PutPose(pp.point.X_WP);
  }
  for (const cell::PairedPoint& pp : points) out.Put(pp.positioner_rad);
  for (const cell::Robot r : kRobots) {
    const bool master = r == cell::Robot::kMaster;
    // The base pose is not stored for scan plans (the positioner moves it in
    // W); the tool poses per point are.
    out.PutPose(Eigen::Isometry3d::Identity());
    out.PutPose(master ? model.master_tool.X_F_T : model.slave_tool.X_F_T);
    for (const cell::PairedPoint& pp : points) {
      const kinematics::Joints& q = master ? pp.master.q : pp.slave.q;
      for (int j = 0; j < 6; ++j) out.Put(q[j]);
    }
    for (size_t i = 0; i < n; ++i) out.PutPose(cell::ToolInW(dual, i, r));
  }
  out.Flush();
  assert(out.written() == TrajectorySize(head.size(), n));
  return out.written();
}

std::string EncodeScanTrajectory(const ScanPlan& plan,
                                 const nlohmann::json& meta) {
  std::string bytes;
  bytes.reserve(ScanTrajectorySize(plan, meta));
  WriteScanTrajectory(plan, meta,
                      [&](std::string_view piece) { bytes.append(piece); });
  return bytes;
}

ScanPlan PlanRasterScan(JobContext& context, bool report_progress,
                        bool defer_checkpoint) {
  StepTimer timer;
  const nlohmann::json& request = context.request();
  ScanPlan plan;
  plan.part =
      api::LoadPart(context.db(), request.at("part_id").get<std::string>());
  const auto& part = plan.part;
  api::Validator v(request);
  auto decoded = api::DecodeScan(v, request, *part);
  if (!decoded)
    throw StageError("planning", "the stored request no longer validates");
  plan.scan = *decoded;
  const api::ScanRequest* scan = &plan.scan;

  const parts::Surface& surface = part->GetSurface(scan->surface);
  plan.surface = &surface;
  // The lines alone: the points are sampled a line at a time as the
  // post-processing reads them, so they are never all in memory.
  plan.raster = planning::PlanRasterLines(surface, scan->raster);
  const planning::RasterPath& raster = plan.raster;
  planning::RasterPointReader raster_points(surface, scan->raster, raster);
  const size_t n = raster_points.size();
  timer.Step("raster");
  if (report_progress) context.Progress(0, static_cast<int64_t>(n));
  if (context.ShouldStop()) throw Stopped();

  // Peak memory is O(points) in the paired trajectory alone (and a bit per
  // point of trigger flags): the post-processing reads the raster's points
  // two lines at a time and writes each point frame straight into the pair
  // it belongs to, which PairAndSolveInPlace then solves.
  const double thickness_mm = surface.wall_thickness_mm();
  plan.dual.points.resize(n);
  plan.triggers.resize(n);
  const planning::PostprocessSummary summary = planning::PostprocessTrajectory(
      n,
      [&](size_t i) {
        const planning::RasterPoint& p = raster_points[i];
        return planning::CamPoint{Eigen::Vector3d(p.x_mm, p.y_mm, p.z_mm),
                                  Eigen::Vector3d(p.tx, p.ty, p.tz)};
      },
      {.x_axis_constraint = scan->x_axis_constraint},
      [&](size_t i, const planning::PointFrame& frame) {
        const planning::RasterPoint& p = raster_points[i];
        cell::ScanPoint& sp = plan.dual.points[i].point;
        sp.X_WP = Eigen::Isometry3d::Identity();
        sp.X_WP.linear() = frame.R_WP;
        sp.X_WP.translation() = frame.p_WP;
        sp.thickness_mm = thickness_mm;
        sp.line = p.line;
        sp.u_mm = p.u_mm;
        sp.v_mm = p.v_mm;
        // What the scan pipeline needs of the raster's points beyond the
        // frames.
        plan.triggers[i] = p.trigger;
      });
  timer.Step("postprocess");
  if (n > 0) plan.mid_point = raster_points[n / 2];
  const nlohmann::json meta = {
      {"x_axis_constraint", scan->x_axis_constraint},
      {"lines", raster.lines.size()},
      {"euler_singular_count", summary.euler_singular_count}};
  if (context.ShouldStop()) throw Stopped();

  // The cell: pair the probes on each point frame, solve both arms, check the
  // path.
  const nlohmann::json cell_request =
      request.value("cell", nlohmann::json::object());
  const cell::MasterTool tool =
      cell::ParseMasterTool(cell_request.value("master_tool", "extension_arm"));
  plan.cell = cell::DualStaubliPreset(CellDimensions(*part), tool);
  const cell::CellModel& model = plan.cell;
  const double water_path_mm = WaterPathMm(request);
  plan.water_path_mm = water_path_mm;
  // The two arms' IK passes, and later the collision checks, on the cores.
  const Parallelism cores = CoresParallelism();
  cell::PairAndSolveInPlace(model, &plan.dual,
                            {.slave_water_path_mm = water_path_mm,
                             .master_water_path_mm = water_path_mm,
                             .parallel = cores});
  timer.Step("pair_and_solve");
  if (context.ShouldStop()) throw Stopped();
  const cell::DualTrajectory& dual = plan.dual;
  cell::FeasibilityReport checks = cell::CheckTrajectory(
      model, dual, {.speed_mm_per_s = scan->speed_mm_per_s, .parallel = cores});
  timer.Step("cell_checks");

  if (report_progress)
    context.Progress(static_cast<int64_t>(n), static_cast<int64_t>(n));

  nlohmann::json violations = nlohmann::json::array();
  for (const auto& v : checks.violations)
    violations.push_back(ViolationJson(v));
  nlohmann::json report = {
      {"feasible", checks.feasible()},
      {"points", n},
      {"lines", raster.lines.size()},
      {"surface", scan->surface},
      {"cell",
       {{"preset", model.preset},
        {"master", model.master.name},
        {"slave", model.slave.name},
        {"master_tool", std::string(cell::ToString(tool))},
        {"water_path_mm", water_path_mm}}},
      {"postprocess",
       {{"x_axis_constraint", scan->x_axis_constraint},
        {"fallback_count", summary.fallback_count},
        {"euler_singular_count", summary.euler_singular_count}}},
      {"checks", violations},
      {"min_clearance_mm", checks.min_clearance_mm},
      {"min_clearance_index", checks.min_clearance_index},
      {"min_clearance_pair", checks.min_clearance_pair},
      {"master", StatsJson(checks.master)},
      {"slave", StatsJson(checks.slave)}};

  {
    // trajectory.bin is encoded straight into the database in pieces, once,
    // never whole in memory.
    std::optional<storage::DeferredCheckpoint> defer;
    if (defer_checkpoint) defer.emplace(context.db());
    storage::Transaction tx(context.db());
    storage::ArtifactRepository artifacts(context.db());
    artifacts.PutInPieces(
        context.job().id, "trajectory.bin", "application/octet-stream",
        ScanTrajectorySize(plan, meta),
        [&](const storage::ArtifactRepository::PieceWriter& write) {
          WriteScanTrajectory(plan, meta, [&](std::string_view piece) {
            write(std::as_bytes(std::span<const char>(piece)));
          });
        });
    timer.Step("encode_and_store");
    report["timing_s"] = timer.json();
    artifacts.Put(context.job().id, "report.json", "application/json",
                  report.dump());
    tx.Commit();
  }
  if (!checks.feasible()) {
    // The plan is kept for inspection, but it must not go to the controllers.
    const cell::Violation& first = checks.violations.front();
    throw StageError("cell", first.message,
                     {{"violation", ViolationJson(first)},
                      {"violations", checks.violations.size()}});
  }
  return plan;
}

}  // namespace utcell::server
