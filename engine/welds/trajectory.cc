#include "engine/welds/trajectory.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::welds {
namespace {

using Eigen::Vector3d;

// Appends with the max-points check; the vector is reserved up front.
class PointSink {
 public:
  PointSink(WeldTrajectory& out, std::size_t max_points)
      : out_(out), max_(max_points) {}
  void Push(const TrajectoryPoint& p) {
    if (out_.points.size() >= max_) {
      std::ostringstream os;
      os << "the trajectory needs more than max_points = " << max_
         << " points; increase motion.resolution_mm or shorten the weld";
      throw utcell::InvalidArgument("motion.resolution_mm", os.str());
    }
    out_.points.push_back(p);
  }
  int size() const { return static_cast<int>(out_.points.size()); }

 private:
  WeldTrajectory& out_;
  std::size_t max_;
};

TrajectoryPoint MakePoint(const CurvePoint& c, const ProfileState& st, double s,
                          double t0, int segment, SegmentKind kind,
                          double sign) {
  TrajectoryPoint p;
  const double g = c.dp.norm();
  const Vector3d tangent = sign * c.dp / g;
  // d²p/ds² = (p'' − (p'·p''/|p'|²)·p') / |p'|², independent of direction.
  const Vector3d curv = (c.ddp - c.dp.dot(c.ddp) / (g * g) * c.dp) / (g * g);
  p.time_s = t0 + st.time_s;
  p.segment = segment;
  p.kind = kind;
  p.s_mm = s;
  p.speed_mm_per_s = st.speed_mm_per_s;
  p.accel_mm_per_s2 = st.accel_mm_per_s2;
  p.position_mm = c.p;
  p.velocity_mm_per_s = st.speed_mm_per_s * tangent;
  p.acceleration_mm_per_s2 = st.accel_mm_per_s2 * tangent +
                             st.speed_mm_per_s * st.speed_mm_per_s * curv;
  p.normal = c.normal;
  return p;
}

// Parameters u_0..u_m of the samples of a curve from u_start over nominal
// length S (S > 0) at resolution N: n = [S/N] steps of N and one of the
// remainder.
void SampleParameters(const Curve& curve, double u_start, double s_mm,
                      double n_mm, Reparametrization method,
                      std::vector<double>& u, std::vector<double>& s) {
  u.clear();
  s.clear();
  const long n = StepCount(s_mm, n_mm);
  u.push_back(u_start);
  s.push_back(0.0);
  for (long k = 0; k < n; ++k) {
    u.push_back(AdvanceByArcLength(curve, u.back(), n_mm, n_mm, method));
    s.push_back(static_cast<double>(k + 1) * n_mm);
  }
  const double rest = s_mm - static_cast<double>(n) * n_mm;
  if (rest > 1e-9 * n_mm) {
    u.push_back(AdvanceByArcLength(curve, u.back(), rest, n_mm, method));
    s.push_back(s_mm);
  } else {
    s.back() = s_mm;
  }
}

struct Segmenter {
  const MotionSpec& motion;
  PointSink& sink;
  double t = 0.0;
  int segment = 0;

  TrapezoidalProfile Profile(double length) const {
    return {length, motion.speed_mm_per_s, motion.accel_mm_per_s2};
  }

  // A curve segment, forward or reversed in time.
  void EmitCurve(const Curve& curve, const std::vector<double>& u,
                 const std::vector<double>& s, SegmentKind kind, bool reverse) {
    const double total = s.back();
    const TrapezoidalProfile prof = Profile(total);
    const std::size_t m = u.size();
    for (std::size_t j = 0; j < m; ++j) {
      const std::size_t k = reverse ? m - 1 - j : j;
      const double sj = reverse ? total - s[k] : s[k];
      sink.Push(MakePoint(curve.eval(u[k]), ProfileAt(prof, sj), sj, t, segment,
                          kind, reverse ? -1.0 : 1.0));
    }
    t += ProfileDuration(prof);
    ++segment;
  }

  // A straight link between two points, interior samples only, N apart; the
  // last is dropped when it would lie within N/100 of the link's end (a link
  // a hair longer than a multiple of N, as between an elbow's sweeps on the
  // torus, left a segment of a micrometre there, whose joint turns the RRPR
  // controller cannot spread over two cycles). The circumferential,
  // longitudinal and branch links end at least 4 % of N from their last
  // point: unchanged.
  void EmitLink(const TrajectoryPoint& a, const TrajectoryPoint& b) {
    const Vector3d d = b.position_mm - a.position_mm;
    const double len = d.norm();
    if (len <= 0.0) return;
    const TrapezoidalProfile prof = Profile(len);
    const long n = StepCount(len, motion.resolution_mm);
    for (long k = 1; k <= n; ++k) {
      const double sk = static_cast<double>(k) * motion.resolution_mm;
      if (sk > len - 0.01 * motion.resolution_mm) break;
      CurvePoint c;
      c.p = a.position_mm + d * (sk / len);
      c.dp = d;
      c.normal = sk < 0.5 * len ? a.normal : b.normal;
      sink.Push(MakePoint(c, ProfileAt(prof, sk), sk, t, segment,
                          SegmentKind::kLink, 1.0));
    }
    t += ProfileDuration(prof);
    ++segment;
  }
};

void ValidateMotion(const WeldShape& weld, const MotionSpec& m) {
  RequirePositive(m.resolution_mm, "motion.resolution_mm", " must be positive");
  RequirePositive(m.speed_mm_per_s, "motion.speed_mm_per_s",
                  " must be positive");
  RequirePositive(m.accel_mm_per_s2, "motion.accel_mm_per_s2",
                  " must be positive");
  if (m.type == MotionType::kMeander) {
    RequirePositive(m.sweep_spacing_mm, "motion.sweep_spacing_mm",
                    " must be positive");
    RequirePositive(m.sweep_length_mm, "motion.sweep_length_mm",
                    " must be positive");
    if (!std::isfinite(m.sweep_offset_mm)) {
      throw utcell::InvalidArgument("motion.sweep_offset_mm",
                                    "motion.sweep_offset_mm must be finite");
    }
    if (std::holds_alternative<BranchWeld>(weld) && m.sweep_offset_mm < 0.0) {
      std::ostringstream os;
      os << "sweep offset " << m.sweep_offset_mm
         << " mm is negative: on a branch weld the sweeps run on the main pipe "
            "away "
            "from the branch; use an offset >= 0";
      throw utcell::InvalidArgument("motion.sweep_offset_mm", os.str());
    }
  }
}

long SweepCount(double weld_length, double spacing, bool closed) {
  const long n = StepCount(weld_length, spacing);
  if (closed) {
    // Sweep starts strictly before the loop closes on the first one.
    const bool exact =
        std::abs(weld_length - static_cast<double>(n) * spacing) <=
        1e-9 * weld_length;
    return std::max(1L, exact ? n : n + 1);
  }
  return n + 1;
}

}  // namespace

ProfileState ProfileAt(const TrapezoidalProfile& p, double s) {
  const double len = p.length_mm, v = p.speed_mm_per_s, a = p.accel_mm_per_s2;
  s = std::clamp(s, 0.0, len);
  // Peak speed: v, or √(a·len) when the segment is too short to reach it.
  const double vp = std::min(v, std::sqrt(a * len));
  const double s_acc = vp * vp / (2.0 * a);
  const double t_acc = vp / a;
  const double t_cruise = (len - 2.0 * s_acc) / vp;
  ProfileState st;
  if (s < s_acc) {
    st.speed_mm_per_s = std::sqrt(2.0 * a * s);
    st.time_s = st.speed_mm_per_s / a;
    st.accel_mm_per_s2 = a;
  } else if (s <= len - s_acc) {
    st.speed_mm_per_s = vp;
    st.time_s = t_acc + (s - s_acc) / vp;
    st.accel_mm_per_s2 = 0.0;
  } else {
    const double r = len - s;
    st.speed_mm_per_s = std::sqrt(2.0 * a * r);
    st.time_s = 2.0 * t_acc + t_cruise - st.speed_mm_per_s / a;
    st.accel_mm_per_s2 = -a;
  }
  return st;
}

double ProfileDuration(const TrapezoidalProfile& p) {
  if (p.length_mm <= 0.0) return 0.0;
  const double vp =
      std::min(p.speed_mm_per_s, std::sqrt(p.accel_mm_per_s2 * p.length_mm));
  return 2.0 * vp / p.accel_mm_per_s2 +
         (p.length_mm - vp * vp / p.accel_mm_per_s2) / vp;
}

std::size_t EstimatePointCount(const WeldShape& weld, const WeldRange& range,
                               const MotionSpec& m) {
  const Curve curve = WeldCurve(weld);
  // A quick length: 64-interval trapezoid rule of |p'| (no adaptivity needed).
  double len = 0.0;
  const int k = 64;
  const double h = (range.end - range.begin) / k;
  for (int i = 0; i <= k; ++i) {
    const double w = (i == 0 || i == k) ? 0.5 : 1.0;
    len += w * curve.eval(range.begin + i * h).dp.norm() * std::abs(h);
  }
  const double n = m.resolution_mm;
  if (m.type == MotionType::kSimple)
    return static_cast<std::size_t>(len / n) + 2;
  const double sweeps = std::floor(len / m.sweep_spacing_mm) + 2.0;
  const double per_sweep = m.sweep_length_mm / n + 2.0;
  const double per_link =
      (m.sweep_spacing_mm + 2.0 * std::abs(m.sweep_offset_mm) +
       2.0 * m.sweep_length_mm) /
          n +
      2.0;
  return static_cast<std::size_t>(sweeps * (per_sweep + per_link));
}

WeldTrajectory GenerateWeldTrajectory(const WeldShape& weld,
                                      const WeldRange& range,
                                      const MotionSpec& motion,
                                      Reparametrization method,
                                      std::size_t max_points) {
  ValidateWeld(weld);
  ValidateMotion(weld, motion);
  if (!(range.end > range.begin)) {
    throw utcell::InvalidArgument("weld.range",
                                  "the weld range end must exceed its begin");
  }
  const std::size_t estimate = EstimatePointCount(weld, range, motion);
  if (estimate > 4 * max_points + 16) {
    std::ostringstream os;
    os << "about " << estimate << " points exceed max_points = " << max_points
       << "; increase motion.resolution_mm or shorten the weld";
    throw utcell::InvalidArgument("motion.resolution_mm", os.str());
  }
  WeldTrajectory out;
  out.points.reserve(std::min(estimate, max_points));
  PointSink sink(out, max_points);
  Segmenter seg{motion, sink};
  const Curve weld_curve = WeldCurve(weld);
  out.weld_length_mm = ArcLength(weld_curve, range.begin, range.end, 1e-12);
  const double n_mm = motion.resolution_mm;
  std::vector<double> u, s, achieved;

  if (motion.type == MotionType::kSimple) {
    SampleParameters(weld_curve, range.begin, out.weld_length_mm, n_mm, method,
                     u, s);
    seg.EmitCurve(weld_curve, u, s, SegmentKind::kWeld, false);
    out.sweeps.reserve(u.size());
    for (std::size_t k = 0; k < u.size(); ++k) {
      out.sweeps.push_back(
          {static_cast<int>(k), u[k], out.points[k].position_mm});
      // Full steps only; the final remainder step is not a spacing of N.
      if (k + 1 < u.size() && s[k + 1] - s[k] == n_mm) {
        achieved.push_back(ArcLength(weld_curve, u[k], u[k + 1], 1e-10));
      }
    }
    out.spacing = MakeErrorReport(achieved, n_mm);
    return out;
  }

  const long count =
      SweepCount(out.weld_length_mm, motion.sweep_spacing_mm, range.closed);
  std::vector<double> offsets, lengths;
  achieved.reserve(static_cast<std::size_t>(count));
  double phi = range.begin;
  const double c = motion.sweep_offset_mm, l = motion.sweep_length_mm;
  // Seed 001 §3.1's simplified algorithm is a rule for the sweep starts
  // only: Δφ = d / R1 along the weld. A sweep is a curve of its own across
  // the weld, with no nominal radius in the seed; stepping its parameter by
  // S / r with the curve's placeholder radius (1) ran 40 mm sweeps thousands
  // of mm long. The sweeps are sampled exactly under the simplified method,
  // so that its error is the spacing's alone, as the seed reports it.
  const Reparametrization sweep_method =
      method == Reparametrization::kSimplified ? Reparametrization::kExact
                                               : method;
  for (long i = 0; i < count; ++i) {
    if (i > 0) {
      const double next = AdvanceByArcLength(
          weld_curve, phi, motion.sweep_spacing_mm, n_mm, method);
      achieved.push_back(ArcLength(weld_curve, phi, next, 1e-10));
      phi = next;
    }
    const Curve sweep = SweepCurve(weld, phi);
    const double v0 = SweepStart(weld, phi);
    const double vc = AdvanceByArcLength(sweep, v0, c, n_mm, sweep_method);
    offsets.push_back(ArcLength(sweep, v0, vc, 1e-10));
    SampleParameters(sweep, vc, l, n_mm, sweep_method, u, s);
    lengths.push_back(ArcLength(sweep, u.front(), u.back(), 1e-10));
    const bool reverse = (i % 2) == 1;
    if (i > 0) {
      // Link from the previous sweep's last point to this sweep's first.
      const TrajectoryPoint from = out.points.back();
      const CurvePoint first = sweep.eval(reverse ? u.back() : u.front());
      TrajectoryPoint to;
      to.position_mm = first.p;
      to.normal = first.normal;
      seg.EmitLink(from, to);
    }
    out.sweeps.push_back({sink.size(), phi, weld_curve.eval(phi).p});
    seg.EmitCurve(sweep, u, s, SegmentKind::kSweep, reverse);
  }
  out.spacing = MakeErrorReport(achieved, motion.sweep_spacing_mm);
  out.offset = MakeErrorReport(offsets, c);
  out.length = MakeErrorReport(lengths, l);
  return out;
}

}  // namespace utcell::welds
