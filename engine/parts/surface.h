#pragma once

#include <Eigen/Core>
#include <span>
#include <string>

namespace utcell::parts {

/// Which surface parameter a raster line runs along.
enum class ScanAxis { kU, kV };

/// The (u, v) domain of a surface, in mm. When `v_periodic`, v wraps with
/// period v_max - v_min (the tube's circumference) and v = v_max is the same
/// curve as v_min.
struct UvBounds {
  double u_min_mm = 0.0;
  double u_max_mm = 0.0;
  double v_min_mm = 0.0;
  double v_max_mm = 0.0;
  bool v_periodic = false;
};

/// A point of a surface with its frame, all in the part frame W (mm).
struct SurfacePoint {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();   // unit, outward
  Eigen::Vector3d du_W = Eigen::Vector3d::UnitX();  // dp/du (not normalised)
  Eigen::Vector3d dv_W = Eigen::Vector3d::UnitY();  // dp/dv (not normalised)
};

/// The closest point of a surface to a query point.
struct SurfaceProjection {
  double u_mm = 0.0;
  double v_mm = 0.0;
  double distance_mm = 0.0;  // |query - p_W|
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
};

/// What a through-transmission beam along the inward normal sees: it enters the
/// material at `entry_W` (the scanned surface, slave side) and leaves it at
/// `exit_W` (the far side, where the master probe is), `thickness_mm` apart.
struct WallCrossing {
  Eigen::Vector3d entry_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d exit_W = Eigen::Vector3d::Zero();
  double thickness_mm = 0.0;
};

/// A sample of a raster line: (u, v), the point and its outward unit normal in
/// W.
struct LineSample {
  double u_mm = 0.0;
  double v_mm = 0.0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();
};

/// A scannable surface of a part: a chart (u, v) ↦ point of W. Immutable after
/// construction, so one instance may be shared between threads.
class Surface {
 public:
  virtual ~Surface() = default;

  /// The surface name as used at the API ("top", "x+", "outer", "mesh", ...).
  virtual const std::string& name() const = 0;
  virtual UvBounds bounds() const = 0;
  /// The nominal wall thickness behind this surface (mm).
  virtual double wall_thickness_mm() const = 0;

  /// Point, outward unit normal and tangents at (u, v) in mm. Throws
  /// InvalidArgument("u_mm" / "v_mm") outside bounds() (periodic v wraps).
  virtual SurfacePoint Evaluate(double u_mm, double v_mm) const = 0;

  /// The closest point of the (bounded) surface to p_W and its (u, v).
  virtual SurfaceProjection Project(const Eigen::Vector3d& p_W) const = 0;

  /// The wall crossing of the beam entering at (u, v) along -n. Throws like
  /// Evaluate.
  virtual WallCrossing CrossWall(double u_mm, double v_mm) const = 0;

  /// Arc length (mm, in W) of the raster line that runs along `axis` at the
  /// other parameter = `fixed_mm`, from `from_mm` to `to_mm` (from ≤ to). The
  /// default integrates |dp/ds| of Evaluate numerically; isometric charts
  /// override it.
  virtual double LineLength(ScanAxis axis, double fixed_mm, double from_mm,
                            double to_mm) const;

  /// Writes out.size() samples of that line, equally spaced by arc length, the
  /// first at `from_mm` and, unless `closed` (a full period: the end equals the
  /// start), the last at `to_mm`. With `closed` the spacing is length /
  /// out.size(). Does not allocate per sample.
  virtual void SampleLine(ScanAxis axis, double fixed_mm, double from_mm,
                          double to_mm, bool closed,
                          std::span<LineSample> out) const;

 protected:
  /// For charts whose u and v are arc length in W (plane, cylinder): exact
  /// versions of the two functions above, used by overrides.
  double IsometricLineLength(double from_mm, double to_mm) const {
    return to_mm - from_mm;
  }
  void IsometricSampleLine(ScanAxis axis, double fixed_mm, double from_mm,
                           double to_mm, bool closed,
                           std::span<LineSample> out) const;
};

/// Wraps v into [v_min, v_max) for a periodic surface; returns v unchanged
/// otherwise.
double WrapV(const UvBounds& b, double v_mm);

/// Throws InvalidArgument("u_mm" / "v_mm") when (u, v) lies outside b (by more
/// than 1e-9 mm); periodic v is accepted anywhere.
void CheckInBounds(const UvBounds& b, double u_mm, double v_mm);

}  // namespace utcell::parts
