#include "hw/cell_plan.h"

#include <cmath>
#include <sstream>
#include <string>
#include <utility>

#include "engine/core/errors.h"

namespace utcell::hw {

PositionerAxis PositionerAxisOf(const cell::CellModel& cell) {
  PositionerAxis axis;
  axis.X_WA = cell.positioner.X_AW.inverse();
  axis.min_rad = cell.positioner.min_rad;
  axis.max_rad = cell.positioner.max_rad;
  axis.max_speed_rad_per_s = cell.positioner.max_speed_rad_per_s;
  return axis;
}

void CheckCellPlan(const cell::CellModel& cell,
                   const cell::DualTrajectory& plan, double speed_mm_per_s) {
  const auto& pts = plan.points;
  if (pts.empty())
    throw InvalidArgument("plan.points",
                          "the cell plan has no points; plan a raster first");
  if (!(speed_mm_per_s > 0.0) || !std::isfinite(speed_mm_per_s)) {
    std::ostringstream msg;
    msg << "speed_mm_per_s = " << speed_mm_per_s
        << " must be a finite number > 0";
    throw InvalidArgument("speed_mm_per_s", msg.str());
  }
  CheckCellPlanPoints(cell, pts, 0, pts.front().positioner_rad);
}

void CheckCellPlanPoints(const cell::CellModel& cell,
                         std::span<const cell::PairedPoint> pts,
                         std::size_t first, double theta0) {
  const bool tracking = cell.positioner.track_each_point;
  // The field's name is made only for a point that fails (a string per
  // point was 350 k allocations on the tube).
  const auto field_of = [first](std::size_t k) {
    return "plan.points[" + std::to_string(first + k) + "]";
  };
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const double theta = pts[i].positioner_rad;
    if (!std::isfinite(theta) || (!tracking && theta != theta0)) {
      const std::string field = field_of(i);
      std::ostringstream msg;
      msg << field << ".positioner_rad = " << theta;
      if (std::isfinite(theta))
        msg << " differs from the first point's " << theta0 << " rad, but the "
            << cell.positioner.name
            << " holds one angle per scan; plan with a constant angle";
      else
        msg << " must be finite";
      throw InvalidArgument(field + ".positioner_rad", msg.str());
    }
    if (!pts[i].master.solved || !pts[i].slave.solved) {
      const std::string field = field_of(i);
      throw Infeasible(field, field + ": the " +
                                  (pts[i].master.solved ? "slave" : "master") +
                                  " arm has no joint solution there; check "
                                  "the plan before running it");
    }
  }
}

PlannedMotion CellMotion(const cell::CellModel& cell,
                         double first_positioner_rad, double speed_mm_per_s) {
  const bool tracking = cell.positioner.track_each_point;
  PlannedMotion m;
  m.master_model = cell.master;
  m.slave_model = cell.slave;
  m.X_FMTM = cell.master_tool.X_FT;
  m.X_FSTS = cell.slave_tool.X_FT;
  m.speed_mm_per_s = speed_mm_per_s;
  // The bases at the angle the motion's θ = 0 stands for: θ = 0 itself with
  // an axis, the constant angle without one.
  const Eigen::Isometry3d X_WC =
      cell::PartPlacement(cell, tracking ? 0.0 : first_positioner_rad)
          .inverse();
  m.X_WM = X_WC * cell.X_CM;
  m.X_WS = X_WC * cell.X_CS;
  if (tracking) m.positioner = PositionerAxisOf(cell);
  return m;
}

PlannedPoint PlannedPointOf(const cell::CellModel& cell, const Joints& q_master,
                            const Joints& q_slave, int line, double u_mm,
                            double v_mm, double positioner_rad) {
  PlannedPoint p;
  p.q_master = q_master;
  p.q_slave = q_slave;
  p.line = line;
  p.u_mm = u_mm;
  p.v_mm = v_mm;
  p.acquire = line >= 0;
  p.positioner_rad = cell.positioner.track_each_point ? positioner_rad : 0.0;
  return p;
}

PlannedMotion MotionFromCellPlan(const cell::CellModel& cell,
                                 const cell::DualTrajectory& plan,
                                 double speed_mm_per_s) {
  CheckCellPlan(cell, plan, speed_mm_per_s);
  const auto& pts = plan.points;
  PlannedMotion m =
      CellMotion(cell, pts.front().positioner_rad, speed_mm_per_s);
  m.points.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const cell::PairedPoint& pp = pts[i];
    m.points[i] =
        PlannedPointOf(cell, pp.master.q, pp.slave.q, pp.point.line,
                       pp.point.u_mm, pp.point.v_mm, pp.positioner_rad);
  }
  return m;
}

MasterPathRatio::MasterPathRatio(PlannedMotion kinematics)
    : m_(std::move(kinematics)) {
  m_.points.clear();
}

void MasterPathRatio::Next(const PlannedPoint& b) {
  const bool had_prev = has_prev_;
  const bool prev_tcp = prev_tcp_valid_;
  has_prev_ = true;
  prev_tcp_valid_ = false;
  if (had_prev) {
    const PlannedPoint& a = prev_;
    const double duv = std::hypot(b.u_mm - a.u_mm, b.v_mm - a.v_mm);
    if (a.acquire && b.acquire && a.line == b.line && a.line >= 0 &&
        duv > 0.0) {
      if (!prev_tcp) tcp_ = MasterTcp(m_, a);
      const Eigen::Vector3d tcp_b = MasterTcp(m_, b);
      surface_mm_ += duv;
      tcp_mm_ += (tcp_b - tcp_).norm();
      tcp_ = tcp_b;
      prev_tcp_valid_ = true;
    }
  }
  prev_ = b;
}

double MasterPathRatio::Ratio() const {
  if (!(surface_mm_ > 0.0))
    throw InvalidArgument("points",
                          "the motion has no scan-line segment with a (u, v) "
                          "length to compare the master path with");
  return tcp_mm_ / surface_mm_;
}

double MasterPathPerSurfaceMm(const PlannedMotion& m) {
  MasterPathRatio ratio(m);
  for (const PlannedPoint& p : m.points) ratio.Next(p);
  return ratio.Ratio();
}

double MasterPathPerSurfaceMm(const PlannedMotion& kinematics,
                              PointSource& points) {
  MasterPathRatio ratio(kinematics);
  std::vector<PlannedPoint> batch;
  for (std::size_t first = 0; first < points.size(); first += kPointReadBatch) {
    batch.resize(std::min(kPointReadBatch, points.size() - first));
    points.Read(first, batch);
    for (const PlannedPoint& p : batch) ratio.Next(p);
  }
  return ratio.Ratio();
}

}  // namespace utcell::hw
