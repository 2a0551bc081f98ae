#pragma once

// Trajectory generators for the four welds (seed 001 §3): simple motion along
// the weld and meandering motion (sweeps across it), sampled at a resolution N
// along the curves with a rest-to-rest trapezoidal speed profile per segment.

#include <Eigen/Core>
#include <cstddef>
#include <vector>

#include "engine/welds/arc_length.h"
#include "engine/welds/weld_shapes.h"

namespace utcell::welds {

enum class MotionType { kSimple, kMeander };

/// Motion parameters (mm, mm/s, mm/s²). Meander: sweeps every
/// `sweep_spacing_mm` (d) along the weld, each from offset c =
/// `sweep_offset_mm` to c + L
/// (`sweep_length_mm`) measured along the sweep curve, traversed alternately
/// out and back, joined by straight link moves.
struct MotionSpec {
  MotionType type = MotionType::kSimple;
  double sweep_spacing_mm = 0.0;
  double sweep_length_mm = 0.0;
  double sweep_offset_mm = 0.0;
  double resolution_mm = 1.0;
  double speed_mm_per_s = 10.0;
  double accel_mm_per_s2 = 100.0;
};

/// Rest-to-rest trapezoidal (triangular when short) profile over a segment
/// length.
struct TrapezoidalProfile {
  double length_mm = 0.0;
  double speed_mm_per_s = 1.0;
  double accel_mm_per_s2 = 1.0;
};
struct ProfileState {
  double time_s = 0.0;
  double speed_mm_per_s = 0.0;
  double accel_mm_per_s2 = 0.0;
};
/// Time, speed and tangential acceleration at distance s ∈ [0, length]
/// (clamped).
ProfileState ProfileAt(const TrapezoidalProfile& profile, double s_mm);
double ProfileDuration(const TrapezoidalProfile& profile);

enum class SegmentKind { kWeld, kSweep, kLink };

/// One sampled point. Position/velocity/acceleration in the base frame B;
/// `normal` is the inward surface normal (the wanted beam direction; for link
/// points the normal of the nearer segment end). `s_mm`/`speed`/`accel` are the
/// profile values along the point's segment.
struct TrajectoryPoint {
  double time_s = 0.0;
  int segment = 0;
  SegmentKind kind = SegmentKind::kWeld;
  double s_mm = 0.0;
  double speed_mm_per_s = 0.0;
  double accel_mm_per_s2 = 0.0;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_mm_per_s = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_mm_per_s2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
};

/// Where a sweep starts: its point index, weld parameter (φ of Eq. 19 for the
/// branch weld; azimuth for circumferential/elbow; mm along the weld for
/// longitudinal) and the point on the weld line. For simple motion, every
/// sampled weld point.
struct SweepStartPoint {
  int index = 0;
  double phi_rad = 0.0;
  Eigen::Vector3d position_mm = Eigen::Vector3d::Zero();
};

/// The generated trajectory and the seed's arc-length error figures (achieved
/// lengths by adaptive quadrature at 1e-10 relative): `spacing` between
/// consecutive sweep starts (against d; for simple motion between consecutive
/// points, against N), `offset` (against c) and `length` (against L) of the
/// sweeps.
struct WeldTrajectory {
  std::vector<TrajectoryPoint> points;
  std::vector<SweepStartPoint> sweeps;
  ArcLengthErrorReport spacing;
  ArcLengthErrorReport offset;
  ArcLengthErrorReport length;
  double weld_length_mm = 0.0;
};

/// Upper bound on the number of points GenerateWeldTrajectory would make
/// (cheap).
std::size_t EstimatePointCount(const WeldShape& weld, const WeldRange& range,
                               const MotionSpec& motion);

/// Generates the trajectory over the weld parameter range. Throws
/// utcell::InvalidArgument naming the field for invalid geometry or motion
/// (resolution, speed, acceleration not positive; spacing or length not
/// positive for meander; negative offset on a branch weld, which would sweep
/// inside the branch pipe), and when the trajectory would exceed `max_points`
/// ("motion.resolution_mm").
WeldTrajectory GenerateWeldTrajectory(const WeldShape& weld,
                                      const WeldRange& range,
                                      const MotionSpec& motion,
                                      Reparametrization method,
                                      std::size_t max_points);

}  // namespace utcell::welds
