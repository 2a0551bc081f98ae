#include "engine/planning/postprocess.h"

#include <Eigen/Geometry>
#include <cassert>
#include <cmath>
#include <sstream>
#include <string>

#include "engine/core/errors.h"

namespace utcell::planning {

PostprocessSummary PostprocessTrajectory(std::size_t n,
                                         const CamPointSource& point,
                                         const PostprocessOptions& options,
                                         const PointFrameSink& emit) {
  if (n == 0) {
    throw InvalidArgument("points",
                          "the trajectory is empty; give at least two distinct "
                          "points");
  }

  // Eq. 10: the initial motion, from the first point to the next distinct one,
  // so that repeated points at the start do not give a zero vector.
  PostprocessSummary summary;
  summary.first_fallback_index = n;
  bool found_motion = false;
  for (std::size_t i = 0; i + 1 < n && !found_motion; ++i) {
    const Eigen::Vector3d d = point(i + 1).p_W - point(i).p_W;
    const double length = d.norm();
    if (length > kMinDisplacementMm) {
      summary.reference_direction_W = d / length;
      found_motion = true;
    }
  }
  if (n == 1) {
    throw InvalidArgument("points",
                          "the trajectory has a single point, so there is no "
                          "motion to give the X axis (seed 000 Eq. 10); give "
                          "at least two distinct points");
  }
  if (!found_motion) {
    std::ostringstream message;
    message << "all " << n << " points coincide (within " << kMinDisplacementMm
            << " mm), so there is no motion to give the X axis (seed 000 Eq. "
               "10); give a trajectory with at least two distinct points";
    throw InvalidArgument("points", message.str());
  }
  const Eigen::Vector3d d0 = summary.reference_direction_W;
  constexpr double kSingularCos2 =
      geometry::kEulerSingularCosBeta * geometry::kEulerSingularCosBeta;

  Eigen::Vector3d motion = d0;  // local motion, only without the constraint
  Eigen::Vector3d x_previous = Eigen::Vector3d::Zero();
  CamPoint current = point(0);
  for (std::size_t i = 0; i < n; ++i) {
    const CamPoint next = i + 1 < n ? point(i + 1) : current;
    const Eigen::Vector3d& oz = current.n_W;  // Eq. 11
    assert(std::abs(oz.squaredNorm() - 1.0) < 1e-9 && "normals must be unit");
    if (!options.x_axis_constraint && i + 1 < n) {
      const Eigen::Vector3d d = next.p_W - current.p_W;
      const double length = d.norm();
      if (length > kMinDisplacementMm) motion = d / length;
    }
    // Eq. 10: the virtual X'. With the constraint it is the same d0 at every
    // point, so Eq. 12–13 give ox = d0 − (d0·oz)·oz normalised: of all axes ⟂
    // oz, the one closest to d0. Hence ox·d0 > 0 everywhere, whatever the
    // direction of the current line, and neighbouring frames differ only as
    // much as their normals do (no turn about the tool axis between lines).
    const Eigen::Vector3d& ox_virtual = options.x_axis_constraint ? d0 : motion;
    Eigen::Vector3d oy = oz.cross(ox_virtual);  // Eq. 12
    double oy_length = oy.norm();
    if (oy_length < kParallelTolerance) {
      // X' ∥ Z: Eq. 12 has no direction. Keep the previous X (smallest turn).
      if (summary.fallback_count++ == 0) summary.first_fallback_index = i;
      if (i > 0) {
        oy = oz.cross(x_previous);
        oy_length = oy.norm();
      }
      if (oy_length < kParallelTolerance) {
        oy = oz.unitOrthogonal();
        oy_length = 1.0;
      }
    }
    oy /= oy_length;
    const Eigen::Vector3d ox = oy.cross(oz);  // Eq. 13, unit as oy ⟂ oz
    PointFrame frame;
    frame.R_WP.col(0) = ox;  // Eq. 14
    frame.R_WP.col(1) = oy;
    frame.R_WP.col(2) = oz;
    frame.p_WP = current.p_W;
    frame.euler = geometry::EulerXyzFromRotation(frame.R_WP);  // Eq. 17–21
    if (oz.y() * oz.y() + oz.z() * oz.z() < kSingularCos2) {
      ++summary.euler_singular_count;
    }
    x_previous = ox;
    emit(i, frame);
    current = next;
  }
  return summary;
}

PostprocessSummary PostprocessTrajectory(std::span<const CamPoint> points,
                                         const PostprocessOptions& options,
                                         std::span<PointFrame> out) {
  if (!points.empty() && out.size() != points.size()) {
    std::ostringstream message;
    message << "the output holds " << out.size() << " frames for "
            << points.size() << " points";
    throw InvalidArgument("points", message.str());
  }
  return PostprocessTrajectory(
      points.size(), [&](std::size_t i) { return points[i]; }, options,
      [&](std::size_t i, const PointFrame& frame) { out[i] = frame; });
}

std::vector<PointFrame> PostprocessTrajectory(std::span<const CamPoint> points,
                                              const PostprocessOptions& options,
                                              PostprocessSummary* summary) {
  std::vector<PointFrame> out(points.size());
  const PostprocessSummary result = PostprocessTrajectory(points, options, out);
  if (summary != nullptr) *summary = result;
  return out;
}

}  // namespace utcell::planning
