#pragma once

// The paired trajectory of a planned raster scan computed whole, as the
// engine's functions give it on the path held in memory: PlanRaster's
// points, post-processed at once, PairAndSolve over all of them. The
// planner (server/jobs/plan_pipeline.cc) never holds it; its trajectory.bin and
// report must be this one's.

#include <vector>

#include "engine/cell/pairing.h"
#include "engine/planning/postprocess.h"
#include "engine/planning/raster.h"
#include "server/jobs/plan_pipeline.h"

namespace utcell::jobs::testing {

/// The plan spec a claimed job runs with (what PlanPipeline decodes).
inline api::PlanJobSpec PlanSpecOf(const JobContext& context) {
  return api::DecodeStoredSpec<api::PlanJobSpec>(context.request());
}
/// The same for a scan job, as far as its planning goes.
inline api::PlanJobSpec ScanSpecOf(const JobContext& context) {
  return api::DecodeStoredSpec<api::ScanJobSpec>(context.request());
}

inline cell::DualTrajectory WholeTrajectory(const ScanPlan& plan) {
  const planning::RasterPath raster =
      planning::PlanRaster(*plan.surface, plan.spec.scan.raster);
  std::vector<planning::CamPoint> cam;
  cam.reserve(raster.points.size());
  for (const planning::RasterPoint& p : raster.points)
    cam.push_back({Eigen::Vector3d(p.x_mm, p.y_mm, p.z_mm),
                   Eigen::Vector3d(p.tx, p.ty, p.tz)});
  const std::vector<planning::PointFrame> frames =
      planning::PostprocessTrajectory(
          cam, {.x_axis_constraint = plan.spec.scan.x_axis_constraint});
  std::vector<cell::ScanPoint> points(frames.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    cell::ScanPoint& sp = points[i];
    sp.X_WP.linear() = frames[i].R_WP;
    sp.X_WP.translation() = frames[i].p_WP;
    sp.thickness_mm = plan.surface->wall_thickness_mm();
    sp.line = raster.points[i].line;
    sp.u_mm = raster.points[i].u_mm;
    sp.v_mm = raster.points[i].v_mm;
  }
  return cell::PairAndSolve(plan.cell, points,
                            {.slave_water_path_mm = plan.water_path_mm,
                             .master_water_path_mm = plan.water_path_mm});
}

/// The raster's trigger flags, whole.
inline std::vector<bool> WholeTriggers(const ScanPlan& plan) {
  const planning::RasterPath raster =
      planning::PlanRaster(*plan.surface, plan.spec.scan.raster);
  std::vector<bool> triggers;
  for (const planning::RasterPoint& p : raster.points)
    triggers.push_back(p.trigger);
  return triggers;
}

}  // namespace utcell::jobs::testing
