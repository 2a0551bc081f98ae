#include "hw/motion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#include "engine/core/errors.h"

namespace utcell::hw {
namespace {

constexpr double kMinSegmentMm = 1e-3;

// Literals, not std::string: the checks run per waypoint, and the strings
// are only built for the error.
void Require(bool ok, const char* field, const char* what) {
  if (!ok) throw InvalidArgument(field, std::string(field) + ": " + what);
}

std::string PointField(std::size_t i) {
  return "points[" + std::to_string(i) + "]";
}

// Speed limit of a segment from one arm's joint speeds: |Δq_j| / L · v ≤
// vmax_j.
double JointSpeedLimit(const kinematics::OpwModel& model, const Joints& a,
                       const Joints& b, double length_mm) {
  double v = std::numeric_limits<double>::infinity();
  for (int j = 0; j < 6; ++j) {
    const double dq = std::abs(b[j] - a[j]);
    if (dq > 0.0)
      v = std::min(v, model.max_speed_rad_per_s[j] * length_mm / dq);
  }
  return v;
}

}  // namespace

void ValidatePositionerAxis(const PositionerAxis& axis) {
  const Eigen::Matrix3d R = axis.X_WA.linear();
  if (!axis.X_WA.matrix().allFinite() ||
      !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-9) ||
      !(R.determinant() > 0.0))
    throw InvalidArgument("positioner.X_WR",
                          "positioner.X_WR must be a finite rigid transform "
                          "(orthonormal, right-handed rotation)");
  if (!std::isfinite(axis.min_rad) || !std::isfinite(axis.max_rad) ||
      !(axis.min_rad < axis.max_rad)) {
    std::ostringstream msg;
    msg << "positioner limits [" << axis.min_rad << ", " << axis.max_rad
        << "] rad must be finite with min_rad < max_rad";
    throw InvalidArgument("positioner.min_rad", msg.str());
  }
  if (!(axis.max_speed_rad_per_s > 0.0) ||
      !std::isfinite(axis.max_speed_rad_per_s)) {
    std::ostringstream msg;
    msg << "positioner.max_speed_rad_per_s = " << axis.max_speed_rad_per_s
        << " must be finite and > 0";
    throw InvalidArgument("positioner.max_speed_rad_per_s", msg.str());
  }
}

Eigen::Isometry3d PositionerMotion(const std::optional<PositionerAxis>& axis,
                                   double positioner_rad) {
  if (!axis) return Eigen::Isometry3d::Identity();
  return axis->X_WA *
         Eigen::AngleAxisd(-positioner_rad, Eigen::Vector3d::UnitZ()) *
         axis->X_WA.inverse();
}

Eigen::Isometry3d MasterBase(const PlannedMotion& m, double positioner_rad) {
  if (!m.positioner) return m.X_WM;
  return PositionerMotion(m.positioner, positioner_rad) * m.X_WM;
}

Eigen::Isometry3d SlaveBase(const PlannedMotion& m, double positioner_rad) {
  if (!m.positioner) return m.X_WS;
  return PositionerMotion(m.positioner, positioner_rad) * m.X_WS;
}

void ValidateProgram(const MotionProgram& p) {
  const std::size_t n = p.q.size();
  Require(n >= 2, "q", "a program needs at least 2 waypoints");
  Require(p.s_mm.size() == n, "s_mm", "must have one value per waypoint");
  Require(p.pass_speed_mm_per_s.size() == n, "pass_speed_mm_per_s",
          "must have one value per waypoint");
  Require(p.segment_speed_mm_per_s.size() == n - 1, "segment_speed_mm_per_s",
          "must have one value per segment");
  Require(p.line_output.size() == n - 1, "line_output",
          "must have one value per segment");
  Require(p.external_rad.empty() || p.external_rad.size() == n, "external_rad",
          "must be empty or have one value per waypoint");
  Require(p.accel_mm_per_s2 > 0.0 && std::isfinite(p.accel_mm_per_s2),
          "accel_mm_per_s2", "must be > 0");
  for (std::size_t i = 0; i < n; ++i) {
    Require(p.q[i].allFinite(), "q", "non-finite joint value");
    Require(p.external_rad.empty() || std::isfinite(p.external_rad[i]),
            "external_rad", "non-finite external axis value");
    Require(std::isfinite(p.s_mm[i]) && (i == 0 || p.s_mm[i] > p.s_mm[i - 1]),
            "s_mm", "must be finite and strictly increasing");
    Require(p.pass_speed_mm_per_s[i] >= 0.0, "pass_speed_mm_per_s",
            "must be >= 0");
    if (i + 1 < n) {
      Require(p.segment_speed_mm_per_s[i] > 0.0 &&
                  std::isfinite(p.segment_speed_mm_per_s[i]),
              "segment_speed_mm_per_s", "must be finite and > 0");
    }
  }
}

Eigen::Isometry3d MasterToolPose(const PlannedMotion& m, const Joints& q,
                                 double positioner_rad) {
  return MasterBase(m, positioner_rad) *
         kinematics::ForwardKinematics(m.master_model, q) * m.X_FMTM;
}

Eigen::Isometry3d SlaveToolPose(const PlannedMotion& m, const Joints& q,
                                double positioner_rad) {
  return SlaveBase(m, positioner_rad) *
         kinematics::ForwardKinematics(m.slave_model, q) * m.X_FSTS;
}

void CheckProgramInputs(const PlannedMotion& motion,
                        const MotionLimits& limits) {
  if (!(motion.speed_mm_per_s > 0.0) || !std::isfinite(motion.speed_mm_per_s)) {
    std::ostringstream msg;
    msg << "speed_mm_per_s = " << motion.speed_mm_per_s << " must be > 0";
    throw InvalidArgument("speed_mm_per_s", msg.str());
  }
  if (!(limits.accel_mm_per_s2 > 0.0) || !std::isfinite(limits.accel_mm_per_s2))
    throw InvalidArgument("accel_mm_per_s2", "accel_mm_per_s2 must be > 0");
  if (!(limits.blend_mm >= 0.0) || !std::isfinite(limits.blend_mm))
    throw InvalidArgument("blend_mm", "blend_mm must be >= 0");
  kinematics::ValidateModel(motion.master_model);
  kinematics::ValidateModel(motion.slave_model);
  if (motion.positioner) ValidatePositionerAxis(*motion.positioner);
}

void CheckPlannedPoint(const PlannedMotion& motion, std::size_t i,
                       const PlannedPoint& point) {
  const std::optional<PositionerAxis>& axis = motion.positioner;
  if (!point.q_master.allFinite() || !point.q_slave.allFinite()) {
    const std::string field = PointField(i);
    throw InvalidArgument(field, field + " has a non-finite joint value");
  }
  const double theta = point.positioner_rad;
  if (!std::isfinite(theta) || (!axis && theta != 0.0)) {
    const std::string field = PointField(i);
    std::ostringstream msg;
    msg << field << ".positioner_rad = " << theta
        << (axis ? " must be finite"
                 : " needs a positioner axis (PlannedMotion::positioner); "
                   "fold a fixed angle into X_WM / X_WS instead");
    throw InvalidArgument(field + ".positioner_rad", msg.str());
  }
  if (axis && !(theta >= axis->min_rad - kinematics::kLimitToleranceRad &&
                theta <= axis->max_rad + kinematics::kLimitToleranceRad)) {
    const std::string field = PointField(i);
    std::ostringstream msg;
    msg << field << ": positioner angle " << theta
        << " rad is outside the axis limits [" << axis->min_rad << ", "
        << axis->max_rad << "] rad";
    throw Infeasible(field, msg.str());
  }
  if (!kinematics::WithinLimits(motion.master_model, point.q_master)) {
    const std::string field = PointField(i);
    throw Infeasible(field, field + ": master joints outside the " +
                                motion.master_model.name + " limits");
  }
  if (!kinematics::WithinLimits(motion.slave_model, point.q_slave)) {
    const std::string field = PointField(i);
    throw Infeasible(field, field + ": slave joints outside the " +
                                motion.slave_model.name + " limits");
  }
}

Eigen::Vector3d MasterTcp(const PlannedMotion& motion,
                          const PlannedPoint& point) {
  return MasterToolPose(motion, point.q_master, point.positioner_rad)
      .translation();
}

double SegmentLengthMm(const Eigen::Vector3d& tcp_a,
                       const Eigen::Vector3d& tcp_b) {
  return std::max((tcp_b - tcp_a).norm(), kMinSegmentMm);
}

double SegmentJointSpeedLimit(const PlannedMotion& motion,
                              const PlannedPoint& a, const PlannedPoint& b,
                              double length_mm) {
  double v_joint = std::min(
      JointSpeedLimit(motion.master_model, a.q_master, b.q_master, length_mm),
      JointSpeedLimit(motion.slave_model, a.q_slave, b.q_slave, length_mm));
  if (motion.positioner) {
    const double dtheta = std::abs(b.positioner_rad - a.positioner_rad);
    if (dtheta > 0.0)
      v_joint = std::min(
          v_joint, motion.positioner->max_speed_rad_per_s * length_mm / dtheta);
  }
  return v_joint;
}

int SegmentLineOutput(const PlannedPoint& a, const PlannedPoint& b) {
  const bool on_line =
      a.acquire && b.acquire && a.line == b.line && a.line >= 0;
  return on_line ? a.line : -1;
}

double CornerPassSpeed(const Eigen::Vector3d& tcp_prev,
                       const Eigen::Vector3d& tcp,
                       const Eigen::Vector3d& tcp_next, double length_in,
                       double length_out, double speed,
                       const MotionLimits& limits) {
  double v = speed;
  const Eigen::Vector3d d_in = tcp - tcp_prev, d_out = tcp_next - tcp;
  if (d_in.norm() > 0.0 && d_out.norm() > 0.0) {
    const double c =
        std::clamp(d_in.dot(d_out) / (d_in.norm() * d_out.norm()), -1.0, 1.0);
    const double turn = std::acos(c);
    if (turn > 1e-9) {
      const double d =
          std::min({limits.blend_mm, 0.5 * length_in, 0.5 * length_out});
      const double r = d / std::tan(0.5 * turn);
      v = std::min(v, std::sqrt(limits.accel_mm_per_s2 * r));
    }
  }
  return v;
}

void CheckSegmentAxisSpeeds(const std::string& who,
                            const kinematics::OpwModel& model,
                            const PositionerAxis* axis, std::size_t i,
                            const Joints& qa, const Joints& qb, double ext_a,
                            double ext_b, double length_mm,
                            double segment_speed_mm_per_s) {
  for (int j = 0; j < 6; ++j) {
    const double w =
        std::abs(qb[j] - qa[j]) / length_mm * segment_speed_mm_per_s;
    if (w > model.max_speed_rad_per_s[j] * (1.0 + 1e-9)) {
      std::ostringstream msg;
      msg << who << ": segment " << i << " needs J" << j + 1 << " at "
          << w * 180.0 / M_PI << " deg/s, above its "
          << model.max_speed_rad_per_s[j] * 180.0 / M_PI
          << " deg/s; lower the segment speed";
      throw Infeasible("segment_speed_mm_per_s[" + std::to_string(i) + "]",
                       msg.str());
    }
  }
  if (axis) {
    const double w =
        std::abs(ext_b - ext_a) / length_mm * segment_speed_mm_per_s;
    if (w > axis->max_speed_rad_per_s * (1.0 + 1e-9)) {
      std::ostringstream msg;
      msg << who << ": segment " << i << " needs the external axis at "
          << w * 180.0 / M_PI << " deg/s, above its "
          << axis->max_speed_rad_per_s * 180.0 / M_PI
          << " deg/s; lower the segment speed";
      throw Infeasible("segment_speed_mm_per_s[" + std::to_string(i) + "]",
                       msg.str());
    }
  }
}

ProgramPair BuildPrograms(const PlannedMotion& motion,
                          const MotionLimits& limits) {
  const auto& pts = motion.points;
  const std::size_t n = pts.size();
  if (n < 2) throw InvalidArgument("points", "a scan needs at least 2 points");
  CheckProgramInputs(motion, limits);
  const bool axis = motion.positioner.has_value();

  ProgramPair out;
  std::vector<Eigen::Vector3d> p(n);
  for (std::size_t i = 0; i < n; ++i) {
    CheckPlannedPoint(motion, i, pts[i]);
    p[i] = MasterTcp(motion, pts[i]);
  }
  for (MotionProgram* prog : {&out.master, &out.slave}) {
    prog->q.resize(n);
    prog->s_mm.resize(n);
    prog->segment_speed_mm_per_s.resize(n - 1);
    prog->pass_speed_mm_per_s.resize(n);
    prog->line_output.resize(n - 1);
    prog->accel_mm_per_s2 = limits.accel_mm_per_s2;
  }
  if (axis) out.master.external_rad.resize(n);
  std::vector<double> length(n - 1);
  double s = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    out.master.q[i] = pts[i].q_master;
    out.slave.q[i] = pts[i].q_slave;
    if (axis) out.master.external_rad[i] = pts[i].positioner_rad;
    if (i > 0) {
      length[i - 1] = SegmentLengthMm(p[i - 1], p[i]);
      s += length[i - 1];
    }
    out.master.s_mm[i] = s;
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double v_joint =
        SegmentJointSpeedLimit(motion, pts[i], pts[i + 1], length[i]);
    if (v_joint < motion.speed_mm_per_s) ++out.speed_limited_segments;
    out.master.segment_speed_mm_per_s[i] =
        std::min(motion.speed_mm_per_s, v_joint);
    out.master.line_output[i] = SegmentLineOutput(pts[i], pts[i + 1]);
  }
  for (std::size_t i = 0; i < n; ++i) {
    out.master.pass_speed_mm_per_s[i] =
        (i == 0 || i + 1 == n)
            ? 0.0
            : CornerPassSpeed(p[i - 1], p[i], p[i + 1], length[i - 1],
                              length[i], motion.speed_mm_per_s, limits);
  }
  out.slave.s_mm = out.master.s_mm;
  out.slave.segment_speed_mm_per_s = out.master.segment_speed_mm_per_s;
  out.slave.pass_speed_mm_per_s = out.master.pass_speed_mm_per_s;
  out.slave.line_output = out.master.line_output;
  return out;
}

std::vector<SurfaceWaypoint> SurfaceTrack(const PlannedMotion& motion) {
  std::vector<SurfaceWaypoint> track(motion.points.size());
  for (std::size_t i = 0; i < track.size(); ++i) {
    const PlannedPoint& p = motion.points[i];
    track[i] = {p.u_mm, p.v_mm, p.line};
  }
  return track;
}

const std::shared_ptr<const TimingLaw::Data>& TimingLaw::Empty() {
  static const auto* const empty =
      new std::shared_ptr<const Data>(std::make_shared<const Data>());
  return *empty;
}

TimingLaw::TimingLaw(const MotionProgram& program) {
  ValidateProgram(program);
  const std::size_t n = program.q.size();
  auto data = std::make_shared<Data>();
  data->accel = program.accel_mm_per_s2;
  data->s = program.s_mm;
  const double accel = data->accel;
  const std::vector<double>& s = data->s;
  std::vector<double>& t = data->t;
  std::vector<double>& v = data->v;
  v.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    double lim = program.pass_speed_mm_per_s[i];
    if (i > 0) lim = std::min(lim, program.segment_speed_mm_per_s[i - 1]);
    if (i + 1 < n) lim = std::min(lim, program.segment_speed_mm_per_s[i]);
    v[i] = (i == 0 || i + 1 == n) ? 0.0 : lim;
  }
  for (std::size_t i = 1; i < n; ++i)
    v[i] = std::min(v[i], timing::Reach(v[i - 1], s[i] - s[i - 1], accel));
  for (std::size_t i = n - 1; i-- > 0;)
    v[i] = std::min(v[i], timing::Reach(v[i + 1], s[i + 1] - s[i], accel));
  std::vector<double>& plateau = data->vp;
  plateau.resize(n - 1);
  t.resize(n);
  t[0] = 0.0;
  for (std::size_t i = 0; i + 1 < n; ++i) {
    plateau[i] =
        timing::Plateau(v[i], v[i + 1], program.segment_speed_mm_per_s[i],
                        s[i + 1] - s[i], accel);
    t[i + 1] = timing::EndTime(t[i], SegmentOf(*data, i));
  }
  d_ = std::move(data);
}

timing::Phases TimingLaw::SegmentOf(const Data& d, std::size_t i) {
  // The same expressions at construction and at every lookup: the phases
  // come out bit for bit the same (a Phases per waypoint would be 56 bytes;
  // the speeds they follow from are 16).
  return timing::PhasesOf(d.v[i], d.v[i + 1], d.vp[i], d.s[i + 1] - d.s[i],
                          d.accel);
}

std::size_t UpperBoundFrom(std::span<const double> x, double v,
                           std::size_t hint) {
  const std::size_t n = x.size();
  for (std::size_t j = hint; j <= hint + 1 && j <= n; ++j) {
    if ((j == 0 || x[j - 1] <= v) && (j == n || v < x[j])) return j;
  }
  return static_cast<std::size_t>(std::upper_bound(x.begin(), x.end(), v) -
                                  x.begin());
}

namespace {

// The last i in [0, last] with x[i] <= v (0 when v < x[0]), as
// clamp(upper_bound(x, v) - 1, 0, last), from the hint.
int FindSegment(const std::vector<double>& x, int last, double v,
                std::atomic<int>& hint) {
  const int h = hint.load(std::memory_order_relaxed);
  const auto j =
      static_cast<int>(UpperBoundFrom(x, v, static_cast<std::size_t>(h) + 1));
  const int i = std::clamp(j - 1, 0, last);
  if (i != h) hint.store(i, std::memory_order_relaxed);
  return i;
}

}  // namespace

int TimingLaw::SegmentAtTime(double tau) const {
  return FindSegment(d_->t, static_cast<int>(d_->vp.size()) - 1, tau,
                     time_hint_.index);
}

int TimingLaw::SegmentAtPath(double s) const {
  return FindSegment(d_->s, static_cast<int>(d_->s.size()) - 2, s,
                     path_hint_.index);
}

double TimingLaw::PathAt(double tau) const {
  const Data& d = *d_;
  const double accel = d.accel;
  const std::vector<double>& s = d.s;
  const std::vector<double>& t = d.t;
  if (d.vp.empty()) return 0.0;
  if (tau <= 0.0) return s.front();
  if (tau >= t.back()) return s.back();
  const int i = SegmentAtTime(tau);
  return s[i] +
         timing::PathInto(SegmentOf(d, i), tau - t[i], s[i + 1] - s[i], accel);
}

double TimingLaw::SpeedAt(double tau) const {
  const Data& d = *d_;
  const double accel = d.accel;
  const std::vector<double>& t = d.t;
  if (d.vp.empty() || tau <= 0.0 || tau >= t.back()) return 0.0;
  const int i = SegmentAtTime(tau);
  return timing::SpeedInto(SegmentOf(d, i), tau - t[i], accel);
}

ProgramPosition TimingLaw::PositionAtPath(double s_mm) const {
  const std::vector<double>& s = d_->s;
  ProgramPosition pos;
  pos.s_mm = std::clamp(s_mm, s.front(), s.back());
  pos.segment = SegmentAtPath(pos.s_mm);
  const double len = s[pos.segment + 1] - s[pos.segment];
  pos.fraction = std::clamp((pos.s_mm - s[pos.segment]) / len, 0.0, 1.0);
  return pos;
}

Joints TimingLaw::JointsAtPath(const MotionProgram& program, double s) const {
  const ProgramPosition pos = PositionAtPath(s);
  return program.q[pos.segment] +
         pos.fraction * (program.q[pos.segment + 1] - program.q[pos.segment]);
}

double TimingLaw::ExternalAtPath(const MotionProgram& program, double s) const {
  if (program.external_rad.empty()) return 0.0;
  const ProgramPosition pos = PositionAtPath(s);
  const double a = program.external_rad[pos.segment];
  return a + pos.fraction * (program.external_rad[pos.segment + 1] - a);
}

}  // namespace utcell::hw
