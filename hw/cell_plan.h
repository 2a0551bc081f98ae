#pragma once

// The upper computer's conversion of a cell plan (engine/cell: the paired,
// IK-solved dual trajectory) into the motion the hw layer executes.
//
// Frames: the cell plan places everything in C, the cell frame, with the part
// on the positioner, X_CW(θ) = X_CA·Rz(θ)·X_AW; the hw layer works in W. The
// bases in W at θ are X_WB(θ) = X_CW(θ)⁻¹·X_CB = X_AW⁻¹·Rz(−θ)·X_CA⁻¹·X_CB,
// which is X_WA·Rz(−θ)·X_WA⁻¹·X_WB(0) with X_WA = X_AW⁻¹ (hw/motion.h).

#include <cstddef>
#include <span>

#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"
#include "hw/motion.h"
#include "hw/streamed_program.h"

namespace utcell::hw {

/// The positioner of `cell` as the master's external axis: X_WA = X_AW⁻¹,
/// the cell positioner's limits and max speed. Never throws.
PositionerAxis PositionerAxisOf(const cell::CellModel& cell);

/// The motion of a cell plan at the commanded master TCP speed (mm/s,
/// relative to the part): the cell's arm models, the bases in W, the tools
/// (cell.master_tool / slave_tool X_FT), and per plan point the joints of
/// both arms, its raster line, (u, v), acquire (every point of a raster line,
/// line ≥ 0, is acquired; the board gates on the line number) and the
/// positioner angle. A tracking positioner (Positioner::track_each_point)
/// becomes PlannedMotion::positioner with X_WM / X_WS at θ = 0 and the angle
/// per point; a fixed one is folded into X_WM / X_WS at the plan's constant
/// angle (no axis, angles 0). MasterToolPose / SlaveToolPose of the result
/// reproduce each point's X_WT.
/// Throws utcell::InvalidArgument("plan.points") for an empty plan,
/// ("speed_mm_per_s") unless finite and > 0,
/// ("plan.points[i].positioner_rad") for a non-finite angle or, with a fixed
/// positioner, an angle different from the first point's;
/// utcell::Infeasible("plan.points[i]") for a point whose master or slave IK
/// was not solved (check the plan first: cell::CheckTrajectory).
PlannedMotion MotionFromCellPlan(const cell::CellModel& cell,
                                 const cell::DualTrajectory& plan,
                                 double speed_mm_per_s);

/// MotionFromCellPlan in two steps, for a plan whose points are read back
/// (the stored trajectory of a scan job), never held whole. First
/// CheckCellPlan (or CheckCellPlanPoints a block at a time), which throws
/// exactly what
/// MotionFromCellPlan throws for `plan` and allocates nothing; then
/// CellMotion, the motion without points (models, bases, tools, speed,
/// positioner axis) for a plan whose first point's positioner angle is
/// `first_positioner_rad`, and PlannedPointOf for each point. Together they
/// give MotionFromCellPlan's motion bit for bit.
void CheckCellPlan(const cell::CellModel& cell,
                   const cell::DualTrajectory& plan, double speed_mm_per_s);
/// CheckCellPlan's per-point checks of the plan's points first, first + 1,
/// ... (`points`), a block at a time for a plan never held whole
/// (server/jobs/plan_pipeline.cc): `theta0` is the positioner angle of the
/// plan's first point. Throws what CheckCellPlan throws for them, naming the
/// point by its index in the plan; allocates nothing otherwise.
void CheckCellPlanPoints(const cell::CellModel& cell,
                         std::span<const cell::PairedPoint> points,
                         std::size_t first, double theta0);
PlannedMotion CellMotion(const cell::CellModel& cell,
                         double first_positioner_rad, double speed_mm_per_s);
/// A plan point as the motion holds it: both arms' joints, the raster line
/// (acquire when ≥ 0), (u, v), and the positioner angle when the cell's
/// positioner tracks each point (0 otherwise: CellMotion folds the fixed angle
/// into the bases). Never throws.
PlannedPoint PlannedPointOf(const cell::CellModel& cell, const Joints& q_master,
                            const Joints& q_slave, int line, double u_mm,
                            double v_mm, double positioner_rad);

/// Master TCP path in W per mm of planned surface path, over the segments of
/// the scan lines (consecutive acquired points of one line): Σ|Δp_TM| /
/// Σ|Δ(u, v)|. The board's increment and the commanded speed are master TCP
/// path on the part; a scan pitch or speed given on the scanned surface is
/// this many times that on the master's path: 1 on a flat wall (the probe
/// moves parallel to the surface), (R − t − z1) / R on a tube of outer radius
/// R scanned round (0.288 for seed 000's tube with 64 mm water), where the
/// master probe circles inside the bore. Throws utcell::InvalidArgument
/// ("points") when no line segment has a (u, v) length.
double MasterPathPerSurfaceMm(const PlannedMotion& motion);
/// The same, of the points read from `points` in order (`kinematics` gives
/// the models, bases and tools; its points are not read), the same bits.
double MasterPathPerSurfaceMm(const PlannedMotion& kinematics,
                              PointSource& points);

/// MasterPathPerSurfaceMm fed the points one at a time, in order (while they
/// are planned, before they are stored): Ratio() after the last is the same
/// bits. `kinematics` gives the models, bases and tools (its points are not
/// kept). A point's TCP is computed once, where a line segment needs it.
class MasterPathRatio {
 public:
  explicit MasterPathRatio(PlannedMotion kinematics);
  void Next(const PlannedPoint& point);
  /// Throws utcell::InvalidArgument("points") as MasterPathPerSurfaceMm.
  double Ratio() const;

 private:
  PlannedMotion m_;
  double tcp_mm_ = 0.0;
  double surface_mm_ = 0.0;
  PlannedPoint prev_;
  bool has_prev_ = false;
  bool prev_tcp_valid_ = false;  // tcp_ is prev_'s
  Eigen::Vector3d tcp_ = Eigen::Vector3d::Zero();
};

}  // namespace utcell::hw
