#include "server/jobs/weld_execution.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::jobs {

ExecutedWeldScan ExecuteWeldScan(const welds::WeldGeometry& geometry,
                                 const welds::PlannedWeldScan& planned,
                                 const welds::WeldPlanRequest& request,
                                 double prf_hz) {
  const kinematics::RrprModel& model = request.manipulator;
  const hw::RrprAxisLimits limits = hw::DefaultRrprAxisLimits();
  hw::RrprControllerSettings settings;
  settings.singularity_margin_mm = request.singularity_margin_mm;
  std::vector<kinematics::RrprJoints> q;
  q.reserve(planned.plan.plan.size());
  for (const welds::WeldPlanPoint& w : planned.plan.plan) q.push_back(w.q);
  const hw::RrprProgram program =
      hw::BuildRrprProgram(model, limits, q, request.motion.speed_mm_per_s,
                           request.motion.accel_mm_per_s2, settings);
  const hw::RrprExecution run =
      hw::ExecuteRrprProgram(model, limits, program, settings);
  if (run.speed_violations > 0 || run.accel_violations > 0) {
    throw Infeasible("motion.speed_mm_per_s",
                     "the executed path exceeds a joint's speed limit in " +
                         std::to_string(run.speed_violations) +
                         " cycles and its acceleration limit in " +
                         std::to_string(run.accel_violations));
  }
  if (run.near_singular_cycles > 0) {
    throw Infeasible(
        "singularity_margin_mm",
        "the executed path comes within " +
            FormatNumber(run.min_singularity_mm) +
            " mm of a singularity at t = " +
            FormatNumber(run.cycles[run.min_singularity_cycle].t_s) + " s");
  }
  // The board triggers in path order; records are in raster order (odd
  // sweeps reversed).
  const std::size_t records = planned.point.size();
  std::vector<std::size_t> order(records);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return planned.point[a] < planned.point[b];
  });
  std::vector<int> points(records);
  for (std::size_t k = 0; k < records; ++k) {
    points[k] = planned.point[order[k]];
  }
  const hw::RrprTriggers t =
      hw::TriggerOnPath(model, program, run, points, prf_hz);
  if (t.missed > 0) {
    throw Infeasible(
        "motion.speed_mm_per_s",
        std::to_string(t.missed) + " triggers missed: the pulser's PRF of " +
            FormatNumber(prf_hz) + " Hz cannot keep up; scan slower");
  }
  ExecutedWeldScan out;
  out.poses.resize(records);
  out.joints.resize(records);
  out.time_s.resize(records);
  out.singularity_mm.resize(records);
  const welds::WeldScanSpec& spec = planned.spec;
  const int ny = static_cast<int>(std::lround((spec.y_far_mm - spec.y_near_mm) /
                                              spec.y_step_mm)) +
                 1;
  for (std::size_t k = 0; k < records; ++k) {
    const std::size_t r = order[k];
    const hw::RrprTrigger& tr = t.triggers[k];
    const int i = static_cast<int>(r) / ny;
    const int j = static_cast<int>(r) % ny;
    const welds::ProbePose grid{spec.s_begin_mm + i * spec.s_step_mm,
                                spec.y_near_mm + j * spec.y_step_mm, spec.side};
    out.poses[r] = welds::WeldCoordinatesNear(geometry, tr.x.head<3>(), grid);
    out.joints[r] = tr.q;
    out.time_s[r] = tr.t_s;
    out.singularity_mm[r] =
        kinematics::RrprSingularityDistances(model, tr.q).min_mm();
    out.max_trigger_error_mm = std::max(
        out.max_trigger_error_mm,
        (tr.x.head<3>() - planned.plan.trajectory.points[tr.point].position_mm)
            .norm());
  }
  out.cycle_s = run.cycle_s;
  out.duration_s = run.duration_s;
  out.max_tracking_error_mm = run.max_tracking_error_mm;
  out.missed_triggers = t.missed;
  out.speed_limited_segments = program.speed_limited_segments;
  out.speed_violations = run.speed_violations;
  out.accel_violations = run.accel_violations;
  out.min_singularity_mm = run.min_singularity_mm;
  return out;
}

}  // namespace utcell::jobs
