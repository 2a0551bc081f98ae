#pragma once

// CAM trajectory input (seed 000 §3): a sequence of [x, y, z, tx, ty, tz] in
// the workpiece frame W — positions in mm and the surface normal (tool axis)
// direction.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <span>
#include <string_view>
#include <vector>

namespace utcell::planning {

/// One trajectory point in W: position (mm) and unit outward normal.
struct CamPoint {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d n_W = Eigen::Vector3d::UnitZ();  ///< unit length
};

/// Default upper bound on the number of points accepted from one input.
inline constexpr std::size_t kDefaultMaxCamPoints = 5'000'000;
/// |coordinate| above this (mm, 1 km) is refused as nonsense before it can
/// overflow later products.
inline constexpr double kMaxCamCoordinateMm = 1e6;

/// Parses CSV text: one point per line, six numbers x, y, z (mm), tx, ty, tz.
/// Separators: ';' if the line has one, else ',' if it has one, else runs of
/// spaces/tabs; spaces around fields are ignored. A non-numeric first data line
/// is a header and is skipped; blank lines and lines starting with '#' are
/// skipped, and
/// '#' starts a comment anywhere; CRLF is accepted. Normals are normalised.
/// Throws InvalidArgument with field "line N" (1-based) when a line has not
/// exactly six numbers, a value is not finite or exceeds kMaxCamCoordinateMm,
/// or a normal is zero; with field "points" when the text holds no point or
/// more than `max_points` (checked before the output grows past max_points).
std::vector<CamPoint> ParseCamCsv(
    std::string_view text, std::size_t max_points = kDefaultMaxCamPoints);

/// Validates and normalises points decoded elsewhere (e.g. from JSON), each
/// [x, y, z, tx, ty, tz] as for ParseCamCsv. Throws InvalidArgument with field
/// "points[i]" (0-based) for a non-finite or too large value or a zero normal,
/// and with field "points" for an empty input or more than `max_points`
/// (checked before allocating).
std::vector<CamPoint> CamPointsFromArrays(
    std::span<const std::array<double, 6>> points,
    std::size_t max_points = kDefaultMaxCamPoints);

}  // namespace utcell::planning
