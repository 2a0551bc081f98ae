#pragma once

// The weld planner behind POST /api/v1/welds/plan: weld + motion +
// re-parametrisation
// + RRPR manipulator → probe trajectory, joints per point, sweep starts, the
// seed's arc-length error report and the singularity distances.

#include <cstddef>
#include <optional>
#include <vector>

#include "engine/kinematics/rrpr.h"
#include "engine/welds/trajectory.h"

namespace utcell::welds {

struct WeldPlanRequest {
  WeldShape weld;
  /// Defaults to DefaultWeldRange(weld).
  std::optional<WeldRange> range;
  MotionSpec motion;
  Reparametrization method = Reparametrization::kExact;
  kinematics::RrprModel manipulator;
  /// Over this many points → utcell::InvalidArgument("motion.resolution_mm").
  std::size_t max_points = 100000;
  /// min(|ρ|, |d3|) must stay above this along the path (mm).
  double singularity_margin_mm = 20.0;
};

/// Task-space point: position (mm), probe orientation φ (rad, Eq. 4) and their
/// first and second time derivatives, and the joints with theirs.
struct WeldPlanPoint {
  kinematics::RrprTask x = kinematics::RrprTask::Zero();
  kinematics::RrprTask xd = kinematics::RrprTask::Zero();
  kinematics::RrprTask xdd = kinematics::RrprTask::Zero();
  kinematics::RrprJoints q = kinematics::RrprJoints::Zero();
  kinematics::RrprJoints qd = kinematics::RrprJoints::Zero();
  kinematics::RrprJoints qdd = kinematics::RrprJoints::Zero();
  double singularity_mm = 0.0;  // min(|ρ|, |d3|)
};

struct SingularitySummary {
  double min_mm = 0.0;  // min over the path of min(|ρ|, |d3|)
  int min_index = 0;
  double min_rho_mm = 0.0;  // min over the path of |ρ| (type 1)
  double min_d3_mm = 0.0;   // min over the path of |d3| (type 2)
  double min_type1_task_mm = 0.0;
  double min_type2_task_mm = 0.0;
};

struct WeldPlan {
  WeldTrajectory trajectory;  // points (time, kind, …), sweeps, error reports
  std::vector<WeldPlanPoint> plan;  // one per trajectory point
  SingularitySummary singularity;
  /// The API's arc_length_error: the sweep spacing report (simple motion: the
  /// point spacing), with max_abs/max_rel the worst of spacing, offset and
  /// length.
  ArcLengthErrorReport arc_length_error;
};

/// The probe orientation φ that turns the beam (y_E, see rrpr.h) onto the
/// inward normal projected into the arm plane at θ1. A 4-DoF arm cannot follow
/// the normal's out-of-plane part; it is dropped.
double ProbePhiForNormal(double theta1_rad, const Eigen::Vector3d& normal);

/// θ1 of Eq. 5 (physical branch) for a position; requires X² + Y² ≥ zk².
double Theta1ForPosition(const kinematics::RrprModel& model,
                         const Eigen::Vector3d& p_mm);

/// Plans the weld. Throws utcell::InvalidArgument for bad input (named field,
/// see GenerateWeldTrajectory) and utcell::Infeasible with field "points[i]"
/// for the first point that is unreachable, outside the joint limits, or within
/// the singularity margin.
WeldPlan PlanWeld(const WeldPlanRequest& request);

/// The default design and placement for the seed's example branch weld (R1 =
/// 300 mm, R2 = 350 mm, z0k = −800 mm, γ = 0; base frame on the V1 axis): the
/// best of DesignSearch (a1 ∈ [0, 800], a4 ∈ [0, 300], step 20 mm; result a1 =
/// 420 mm, a4 = 180 mm, min distance 304.7 mm) for the seed's meander (d = 30,
/// c = 10, L = 60, N = 6 mm), zk = 0 (which puts the type-1 cylinder on the
/// pipe axis), xk = 0, yk = 80 mm (probe stand-off along the beam), φk = 0, d3
/// ∈ [0, 900] mm, θ1 ±4π, θ2 and θ4 ±2π.
kinematics::RrprModel DefaultRrprModel();

/// The seed's example branch weld in mm.
BranchWeld SeedExampleBranchWeld();
MotionSpec SeedExampleMeander();

/// Grid search over a1 ∈ [a1_lo, a1_hi] and a4 ∈ [a4_lo, a4_hi] (step in mm) of
/// the base model, maximising the minimum over the trajectory of min(|ρ|, |d3|,
/// d3_max − d3) (distance to either singularity or to the end of the stroke);
/// ties broken by the larger min(d3, d3_max − d3); unreachable or out-of-limit
/// candidates score −inf. Returns the best model and its
/// score (mm).
struct DesignSearchResult {
  kinematics::RrprModel model;
  double score_mm = 0.0;
};
DesignSearchResult DesignSearch(const WeldTrajectory& trajectory,
                                const kinematics::RrprModel& base, double a1_lo,
                                double a1_hi, double a4_lo, double a4_hi,
                                double step_mm);

}  // namespace utcell::welds
