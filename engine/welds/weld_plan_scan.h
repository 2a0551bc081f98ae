#pragma once

// The weld scan along seed 001's meander as welds/plan computes it for the
// RRPR manipulator: the sweeps (d apart along the weld, from offset c to
// c + L, points N apart) are the scan's raster, each record has the joints
// the plan gives its point, and the plan has checked joint limits and the
// singularity margin along the whole path (PlanWeld).

#include <vector>

#include "engine/welds/planner.h"
#include "engine/welds/weld_scan.h"

namespace utcell::welds {

struct PlannedWeldScan {
  WeldPlan plan;
  /// The raster: s_begin/s_step/s_end from the sweeps, y_near = c, y_step =
  /// N, y_far = c + L, side +1; levels and bins from the caller's spec.
  WeldScanSpec spec;
  /// Per record (index i · y_count + j): the plan's point index, joints and
  /// distance to the nearer singularity (min(|ρ|, |d3|)).
  std::vector<int> point;
  std::vector<kinematics::RrprJoints> joints;
  std::vector<double> singularity_mm;
  double min_singularity_mm = 0.0;
  /// Largest distance between a planned probe position and the point of its
  /// weld coordinates (the grid the scan assumes).
  double max_grid_error_mm = 0.0;
};

/// Plans `request` on the geometry's weld (request.weld is replaced by it)
/// and lays its sweeps out as the scan's raster. Throws
/// InvalidArgument("motion.type") unless the motion meanders (simple motion
/// rides the weld line, where an angle-beam probe cannot sit: seed 001 moves
/// a phased array that way), from PlanWeld (Infeasible "points[i]" for a point
/// out of reach, out of the joint limits or within the singularity margin),
/// from ValidateWeldScan, and Infeasible("motion.reparametrization") when the
/// planned positions stray more than `max_grid_error_mm` from the grid (the
/// simplified method's sweep spacing).
PlannedWeldScan PlanWeldScan(const WeldGeometry& geometry,
                             WeldPlanRequest request,
                             const WeldScanSpec& levels,
                             double max_grid_error_mm = 0.1);

/// The weld coordinates (s, y) of a probe position `p_mm` (base frame B, as
/// the plan's) near `guess`: Gauss-Newton on the outer surface's point
/// WeldGeometry::Frame(s, y).p, least squares in 3-D (a distance off the
/// surface along the normal is ignored), the Jacobian by forward differences
/// (h = 1e-3 mm), until a step is under 1e-3 mm (at most 8): the result is
/// then within about 1e-8 mm. A position micrometres from the guess takes
/// one step (three Frame calls). The side is the guess's. Never throws but
/// from Frame.
ProbePose WeldCoordinatesNear(const WeldGeometry& geometry,
                              const Eigen::Vector3d& p_mm,
                              const ProbePose& guess);

}  // namespace utcell::welds
