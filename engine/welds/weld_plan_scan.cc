#include "engine/welds/weld_plan_scan.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::welds {

PlannedWeldScan PlanWeldScan(const WeldGeometry& geometry,
                             WeldPlanRequest request,
                             const WeldScanSpec& levels,
                             double max_grid_error_mm) {
  Require(request.motion.type == MotionType::kMeander, "motion.type", [] {
    return std::string(
        "a weld inspection with an angle-beam probe needs meandering motion "
        "(simple motion rides the weld line, on the cap)");
  });
  request.weld = geometry.part().shape;
  PlannedWeldScan out;
  out.plan = PlanWeld(request);
  const WeldTrajectory& t = out.plan.trajectory;
  const MotionSpec& m = request.motion;
  const int ny =
      static_cast<int>(std::lround(m.sweep_length_mm / m.resolution_mm)) + 1;
  Require(std::abs((ny - 1) * m.resolution_mm - m.sweep_length_mm) <
              1e-9 * m.sweep_length_mm,
          "motion.sweep_length_mm", [&] {
            return ValueMessage("sweep_length_mm", m.sweep_length_mm,
                                " mm must be a multiple of resolution_mm for "
                                "the sweeps to make a raster");
          });
  const int ns = static_cast<int>(t.sweeps.size());
  Require(ns >= 1, "range",
          [] { return std::string("the plan has no sweeps"); });
  WeldScanSpec& spec = out.spec;
  spec = levels;
  const double s0 = geometry.ArcLengthAt(t.sweeps[0].phi_rad);
  spec.s_begin_mm = s0;
  spec.s_step_mm = m.sweep_spacing_mm;
  spec.s_end_mm = s0 + (ns - 1) * m.sweep_spacing_mm;
  spec.y_near_mm = m.sweep_offset_mm;
  spec.y_step_mm = m.resolution_mm;
  spec.y_far_mm = m.sweep_offset_mm + m.sweep_length_mm;
  spec.side = 1;
  ValidateWeldScan(geometry, spec);
  const std::size_t records = static_cast<std::size_t>(ns) * ny;
  out.point.resize(records);
  out.joints.resize(records);
  out.singularity_mm.resize(records);
  out.min_singularity_mm = out.plan.singularity.min_mm;
  for (int i = 0; i < ns; ++i) {
    const int first = t.sweeps[i].index;
    Require(first + ny <= static_cast<int>(t.points.size()), "motion", [] {
      return std::string("a sweep of the plan is shorter than its raster row");
    });
    const double s = s0 + i * m.sweep_spacing_mm;
    out.max_grid_error_mm =
        std::max(out.max_grid_error_mm,
                 std::abs(geometry.ArcLengthAt(t.sweeps[i].phi_rad) - s));
    for (int k = 0; k < ny; ++k) {
      // Odd sweeps run back towards the weld.
      const int j = i % 2 == 0 ? k : ny - 1 - k;
      const int p = first + k;
      const std::size_t r = static_cast<std::size_t>(i) * ny + j;
      out.point[r] = p;
      out.joints[r] = out.plan.plan[p].q;
      out.singularity_mm[r] = out.plan.plan[p].singularity_mm;
      const Eigen::Vector3d grid =
          geometry.Frame(s, spec.y_near_mm + j * spec.y_step_mm).p;
      out.max_grid_error_mm = std::max(out.max_grid_error_mm,
                                       (t.points[p].position_mm - grid).norm());
    }
  }
  if (!(out.max_grid_error_mm <= max_grid_error_mm)) {
    throw Infeasible("motion.reparametrization",
                     "the planned probe positions stray " +
                         FormatNumber(out.max_grid_error_mm) +
                         " mm from the scan's grid (" +
                         FormatNumber(max_grid_error_mm) +
                         " mm allowed); plan with the taylor or exact method");
  }
  return out;
}

ProbePose WeldCoordinatesNear(const WeldGeometry& geometry,
                              const Eigen::Vector3d& p_mm,
                              const ProbePose& guess) {
  constexpr double kH = 1e-3;
  ProbePose pose = guess;
  for (int step = 0; step < 8; ++step) {
    const double s = pose.s_mm;
    const double y = pose.y_mm;
    const Eigen::Vector3d p0 = geometry.Frame(s, y).p;
    Eigen::Matrix<double, 3, 2> j;
    j.col(0) = (geometry.Frame(s + kH, y).p - p0) / kH;
    j.col(1) = (geometry.Frame(s, y + kH).p - p0) / kH;
    const Eigen::Vector2d d =
        (j.transpose() * j).ldlt().solve(j.transpose() * (p_mm - p0));
    pose.s_mm += d[0];
    pose.y_mm += d[1];
    // Gauss-Newton on a near-zero residual converges quadratically: after a
    // step under 1e-3 mm the next would be some 1e-8 mm (the surface's
    // curvature, under 0.01 / mm here, times the step squared, plus the
    // forward difference's h·κ relative error of the step).
    if (d.norm() < 1e-3) break;
  }
  return pose;
}

}  // namespace utcell::welds
