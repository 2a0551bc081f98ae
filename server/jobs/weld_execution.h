#pragma once

// The planned weld scan run through the emulated RRPR controller and its
// position-triggered board (hw/rrpr_controller.h): the A-scans of a
// pulse_echo_weld job are synthesised at the executed, triggered probe poses.

#include <vector>

#include "engine/welds/weld_plan_scan.h"
#include "hw/rrpr_controller.h"

namespace utcell::jobs {

/// Per record (the plan's record order, i · y_count + j) the triggered pose
/// in weld coordinates, the executed joints, the trigger time and the
/// distance to the nearer singularity there; and the run's summary.
struct ExecutedWeldScan {
  std::vector<welds::ProbePose> poses;
  std::vector<kinematics::RrprJoints> joints;
  std::vector<double> time_s;
  std::vector<double> singularity_mm;
  double cycle_s = 0.0;
  double duration_s = 0.0;
  double max_tracking_error_mm = 0.0;
  /// Largest distance between a triggered probe position and its planned
  /// point (mm).
  double max_trigger_error_mm = 0.0;
  int missed_triggers = 0;
  int speed_limited_segments = 0;
  int speed_violations = 0;
  int accel_violations = 0;
  double min_singularity_mm = 0.0;  ///< along every executed cycle
};

/// Builds the controller's program from the plan's joints (commanded speed
/// and acceleration from `motion`, joint limits hw::DefaultRrprAxisLimits),
/// executes it at the cell's 4 ms cycle and triggers at every record's plan
/// point at `prf_hz`. Throws from hw::BuildRrprProgram (Infeasible
/// "points[i]"), Infeasible("motion.speed_mm_per_s") when triggers are missed
/// (the pulser's PRF cannot keep up) or the executed path leaves the joint
/// speed or acceleration limits, Infeasible("singularity_margin_mm") when an
/// executed cycle comes within the margin of a singularity.
ExecutedWeldScan ExecuteWeldScan(const welds::WeldGeometry& geometry,
                                 const welds::PlannedWeldScan& planned,
                                 const welds::WeldPlanRequest& request,
                                 double prf_hz);

}  // namespace utcell::jobs
