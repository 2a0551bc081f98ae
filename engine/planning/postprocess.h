#pragma once

// Trajectory post-processing of seed 000 §3: the X-axis constraint (Eq. 10–14)
// that turns CAM points [x, y, z, tx, ty, tz] into full point frames {P_i} (the
// paper's {F_i}) and their X-Y-Z Euler angles (Eq. 15–21).

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <span>
#include <vector>

#include "engine/geometry/euler.h"
#include "engine/planning/cam_import.h"

namespace utcell::planning {

struct PostprocessOptions {
  /// true: the paper's X-axis constraint, every X axis keeps the direction of
  /// the initial motion. false: X follows the local motion direction (it flips
  /// on the return lines of a zig-zag), to show what the constraint avoids.
  bool x_axis_constraint = true;
};

/// One post-processed point: the pose X_WP of the point frame {P_i} in W.
struct PointFrame {
  Eigen::Matrix3d R_WP;  ///< columns X, Y, Z of {P_i} in W (Eq. 14); Z = normal
  Eigen::Vector3d p_WP;  ///< position (mm) in W
  geometry::EulerXyz euler;  ///< X-Y-Z Euler angles of R_WP (Eq. 15–21), rad
};

/// What the run did besides the frames.
struct PostprocessSummary {
  /// d0: the unit direction of the first non-zero displacement (Eq. 10's ox').
  Eigen::Vector3d reference_direction_W = Eigen::Vector3d::UnitX();
  /// Points where the virtual X' was (nearly) parallel to the normal, so X was
  /// taken from the previous point's X instead (see kParallelTolerance).
  std::size_t fallback_count = 0;
  /// Index of the first such point; points.size() when there is none.
  std::size_t first_fallback_index = 0;
  /// Points whose Euler angles are in the singular branch (Eq. 20–21, β =
  /// ±90°).
  std::size_t euler_singular_count = 0;
};

/// Below this sine of the angle between the virtual X' and the normal Z, Z × X'
/// is too short to give a direction (the tool axis runs along the motion); the
/// point then keeps the previous point's X projected onto its tangent plane,
/// which is the smallest turn about the tool axis.
inline constexpr double kParallelTolerance = 1e-6;
/// Displacements shorter than this (mm) are "no motion": repeated points.
inline constexpr double kMinDisplacementMm = 1e-6;

/// The X-axis constraint, Eq. 10–14, for every point:
///   ox' = virtual X (Eq. 10), oz = (tx, ty, tz) (Eq. 11), oy = oz × ox' (Eq.
///   12, normalised), ox = oy × oz (Eq. 13), R = [ox oy oz] (Eq. 14),
/// then α, β, γ by Eq. 17–21. With the constraint, ox' is one vector for the
/// whole trajectory: d0 = P_b − P_a of the first two distinct points (Eq. 10,
/// "the initial motion"), so ox = d0 projected onto each point's tangent plane.
/// That keeps every X on the side of d0 (ox·d0 > 0) on return lines and on the
/// steps between lines alike, which is what the paper's "the adjacent line
/// points to the previous point from the current point" achieves on a zig-zag,
/// without depending on how the lines or steps are laid out. Without it, ox' is
/// the local motion (forward difference; the last point and repeated points
/// keep the last non-zero one). When ox' ∥ oz at a point, X is the previous
/// point's X projected (see kParallelTolerance; at the first point any axis ⟂
/// Z).
///
/// `points`: positions (mm) and unit normals in W (as returned by cam_import).
/// `out` must have points.size() elements; it is filled, nothing is allocated.
/// Throws InvalidArgument("points", ...) when `points` is empty, when all
/// points coincide (no motion gives no X direction), or when out.size()
/// differs.
PostprocessSummary PostprocessTrajectory(std::span<const CamPoint> points,
                                         const PostprocessOptions& options,
                                         std::span<PointFrame> out);

/// Same, streaming: `point(i)` gives point i, i < n (it may be asked for a
/// point more than once, in any order); `emit(i, frame)` receives the frames
/// in order, each once. Holds no per-point array of its own, so a caller can
/// read the points from where they are (a raster) and write the frames into
/// where they go. Throws as above (for n instead of points.size()), and what
/// `point` and `emit` throw.
using CamPointSource = std::function<CamPoint(std::size_t i)>;
using PointFrameSink =
    std::function<void(std::size_t i, const PointFrame& frame)>;
PostprocessSummary PostprocessTrajectory(std::size_t n,
                                         const CamPointSource& point,
                                         const PostprocessOptions& options,
                                         const PointFrameSink& emit);

/// Same, allocating the output.
std::vector<PointFrame> PostprocessTrajectory(
    std::span<const CamPoint> points, const PostprocessOptions& options = {},
    PostprocessSummary* summary = nullptr);

}  // namespace utcell::planning
