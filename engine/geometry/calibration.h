#pragma once

// Frame calibration of the dual-robot cell, seed 000 §2.3–2.4:
//  - robot↔robot: X_SM from the same physical points touched by both robots'
//  measuring
//    tips, either by the paper's exact 4-point solution (Eq. 1–3, then
//    re-orthonormalisation) or by a least-squares rigid fit over N ≥ 3 pairs;
//  - workpiece: X_BW from three points measured by one robot (Eq. 5–7), and the
//  other
//    base's X_SW / X_MW through X_SM (Eq. 8–9).
// Positions in mm. Error `field`s use the API's names ("master_points_mm[2]",
// "origin_mm", ...).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace utcell::geometry {

/// Thresholds for refusing point sets that cannot determine a transform.
struct CalibrationOptions {
  /// Two points of one set closer than this are the same point measured twice.
  double min_point_separation_mm = 1.0;
  /// The points' RMS spread off their best-fit line (least squares) or plane
  /// (exact 4-point) must reach this, absolutely...
  double min_thickness_mm = 10.0;
  /// ...and as a fraction of their RMS spread along the main axis: a thin set
  /// leaves the rotation about that line (or the 4×4 of Eq. 2) ill-determined,
  /// and the noise is amplified by about 1/fraction at the lever arm of the far
  /// robot.
  double min_relative_thickness = 0.05;
  /// Upper bound on the number of pairs (the duplicate check is quadratic).
  std::size_t max_points = 1000;
};

enum class CalibrationMethod {
  kLeastSquares,  ///< rigid fit (Kabsch) over N ≥ 3 pairs: the default
  kExact4Point,   ///< seed 000 Eq. 1–3 with exactly 4 non-coplanar pairs
};

/// The result of a robot↔robot calibration.
struct RobotCalibration {
  /// Pose of the master base M in the slave base S (the paper's ₘˢT): p_S =
  /// X_SM·p_M.
  Eigen::Isometry3d X_SM = Eigen::Isometry3d::Identity();
  /// |X_SM·p_M,i − p_S,i| (mm) for each pair, in input order.
  std::vector<double> residuals_mm;
  double rms_mm = 0.0;
  double max_residual_mm = 0.0;
  /// "least_squares" or "exact_4_point".
  std::string method;
  /// Exact 4-point only: max |AᵀA − I| of the raw 3×3 block A of Eq. 3 before
  /// orthonormalisation (0 for least squares). Large values mean inconsistent
  /// data.
  double orthonormality_error = 0.0;
  /// The conditioning measure that was checked: RMS thickness off the best-fit
  /// line (least squares) or plane (exact) over the RMS spread along the main
  /// axis.
  double relative_thickness = 0.0;
};

/// Least-squares rigid fit: the rotation and translation minimising
/// Σ |R·p_M,i + p − p_S,i|² (centroids, SVD of the cross-covariance, det = +1
/// guard). `points_M[i]` (mm, in M) and `points_S[i]` (mm, in S) are the same
/// physical point. Throws InvalidArgument when the counts differ, N < 3 or N >
/// max_points, a value is not finite, two points of a set coincide, or a set is
/// (nearly) collinear.
RobotCalibration CalibrateRobotsLeastSquares(
    std::span<const Eigen::Vector3d> points_M,
    std::span<const Eigen::Vector3d> points_S,
    const CalibrationOptions& options = {});

/// Seed 000 Eq. 1–3: with the homogeneous 4×4 matrices [ᴹPᵢ; 1] and [ˢPᵢ; 1] of
/// the four points as columns, ₘˢT = S·M⁻¹ (unique when |M| ≠ 0, i.e. the
/// points are not coplanar). The 3×3 block is then replaced by its nearest
/// rotation (SVD, det = +1; the paper uses Lu's orthonormalisation to the same
/// end), and the translation is recomputed as s̄ − R·m̄ so that the centroids
/// still map onto each other: keeping Eq. 3's translation would carry the
/// rotation's correction times the centroid's distance from M (metres away)
/// into the origin. Throws InvalidArgument unless there are exactly 4 finite,
/// distinct, well non-coplanar pairs.
RobotCalibration CalibrateRobotsExact4Point(
    std::span<const Eigen::Vector3d> points_M,
    std::span<const Eigen::Vector3d> points_S,
    const CalibrationOptions& options = {});

/// Dispatches on `method`; the API uses kLeastSquares for any N ≥ 3.
RobotCalibration CalibrateRobots(std::span<const Eigen::Vector3d> points_M,
                                 std::span<const Eigen::Vector3d> points_S,
                                 CalibrationMethod method,
                                 const CalibrationOptions& options = {});

/// Thresholds for the three workpiece points.
struct WorkpieceCalibrationOptions {
  /// The x point and the xy point must be at least this far from the origin
  /// point.
  double min_distance_mm = 10.0;
  /// The angle at the origin between the two directions must lie in
  /// [min_angle_rad, π − min_angle_rad]; 5° by default.
  double min_angle_rad = 5.0 * 3.14159265358979323846 / 180.0;
};

/// Seed 000 Eq. 5–7: the workpiece frame W in the base B (M or S) of the robot
/// that measured the three points, all in B, mm: the origin O_w, a point on +x,
/// and a point in the xy plane on the +y side. x = (X − O)/|X − O|, y' = (Y −
/// O)/|Y − O|, z = x × y' normalised (Eq. 5 leaves the normalisation implicit),
/// y = z × x. Returns X_BW = [x y z O; 0 0 0 1]. Throws InvalidArgument
/// ("origin_mm", "x_point_mm", "xy_point_mm") for non-finite values, points
/// closer than min_distance_mm to the origin, or a (nearly) collinear triple.
Eigen::Isometry3d WorkpieceFrameFromPoints(
    const Eigen::Vector3d& origin_B, const Eigen::Vector3d& x_point_B,
    const Eigen::Vector3d& xy_point_B,
    const WorkpieceCalibrationOptions& options = {});

/// Seed 000 Eq. 8: X_SW = X_SM·X_MW (the frame measured by the master, seen
/// from S).
Eigen::Isometry3d WorkpieceInSlave(const Eigen::Isometry3d& X_SM,
                                   const Eigen::Isometry3d& X_MW);

/// Seed 000 Eq. 9: X_MW = X_SM⁻¹·X_SW (the frame measured by the slave, seen
/// from M).
Eigen::Isometry3d WorkpieceInMaster(const Eigen::Isometry3d& X_SM,
                                    const Eigen::Isometry3d& X_SW);

}  // namespace utcell::geometry
