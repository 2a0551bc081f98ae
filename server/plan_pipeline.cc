#include "server/plan_pipeline.h"

#include "api/part_json.h"
#include "api/scan_json.h"
#include "api/trajectory_codec.h"
#include "engine/planning/postprocess.h"
#include "storage/artifact_repository.h"

namespace utcell::server {

namespace {

planning::EstimateLimits Limits(const api::ApiContext& context) {
  return {.max_points = static_cast<int64_t>(context.limits.max_scan_points),
          .max_ascan_bytes = static_cast<int64_t>(context.limits.max_ascan_bytes)};
}

void ValidateCell(api::Validator& v) {
  if (!v.Object("/cell", false)) return;
  v.RejectUnknown("/cell", {"preset", "master_tool"});
  v.Enum("/cell/preset", {"dual_staubli"}, false);
  v.Enum("/cell/master_tool", {"extension_arm", "probe"}, false);
}

}  // namespace

api::JobMode PlanJobMode() {
  api::JobMode mode;
  // Planning is recomputed from the request in a second or two: nothing to resume.
  mode.resumable = false;
  mode.validate = [](api::Validator& v, const nlohmann::json& request,
                     const api::ApiContext& context, std::string* part_id) {
    v.RejectUnknown("", {"mode", "part_id", "scan", "cell", "ultrasound", "emulation"});
    auto id = v.String("/part_id");
    ValidateCell(v);
    if (!id) return nlohmann::json::object();
    auto part = api::LoadPart(context.database(), *id);
    *part_id = *id;
    auto scan = api::DecodeScan(v, request, *part);
    if (!scan) return nlohmann::json::object();
    auto estimate = api::EstimateAndCheck(*scan, *part, Limits(context));
    return api::EstimateJson(estimate);
  };
  return mode;
}

void PlanPipeline::Run(JobContext& context) {
  context.SetState(storage::JobState::kPlanning);
  const nlohmann::json& request = context.request();
  auto part = api::LoadPart(context.db(), request.at("part_id").get<std::string>());
  api::Validator v(request);
  auto scan = api::DecodeScan(v, request, *part);
  if (!scan) throw StageError("planning", "the stored request no longer validates");

  const parts::Surface& surface = part->GetSurface(scan->surface);
  planning::RasterPath raster = planning::PlanRaster(surface, scan->raster);
  const size_t n = raster.points.size();
  context.Progress(0, static_cast<int64_t>(n));
  if (context.ShouldStop()) throw Stopped();

  std::vector<planning::CamPoint> cam(n);
  for (size_t i = 0; i < n; ++i) {
    const auto& p = raster.points[i];
    cam[i].p_W = Eigen::Vector3d(p.x_mm, p.y_mm, p.z_mm);
    cam[i].n_W = Eigen::Vector3d(p.tx, p.ty, p.tz);
  }
  planning::PostprocessSummary summary;
  auto frames = planning::PostprocessTrajectory(
      cam, {.x_axis_constraint = scan->x_axis_constraint}, &summary);

  api::StoredTrajectory trajectory;
  trajectory.surface = scan->surface;
  trajectory.line.resize(n);
  trajectory.u_mm.resize(n);
  trajectory.v_mm.resize(n);
  trajectory.X_W_point.resize(n);
  for (size_t i = 0; i < n; ++i) {
    trajectory.line[i] = raster.points[i].line;
    trajectory.u_mm[i] = raster.points[i].u_mm;
    trajectory.v_mm[i] = raster.points[i].v_mm;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = frames[i].R_WP;
    X.translation() = frames[i].p_WP;
    trajectory.X_W_point[i] = X;
  }
  trajectory.meta = {{"x_axis_constraint", scan->x_axis_constraint},
                     {"lines", raster.lines.size()},
                     {"euler_singular_count", summary.euler_singular_count}};
  context.Progress(static_cast<int64_t>(n), static_cast<int64_t>(n));

  nlohmann::json report = {{"points", n},
                           {"lines", raster.lines.size()},
                           {"surface", scan->surface},
                           {"postprocess",
                            {{"x_axis_constraint", scan->x_axis_constraint},
                             {"fallback_count", summary.fallback_count},
                             {"euler_singular_count", summary.euler_singular_count}}}};

  storage::Transaction tx(context.db());
  storage::ArtifactRepository artifacts(context.db());
  artifacts.Put(context.job().id, "trajectory.bin", "application/octet-stream",
                api::EncodeTrajectory(trajectory));
  artifacts.Put(context.job().id, "report.json", "application/json", report.dump());
  tx.Commit();
}

}  // namespace utcell::server
