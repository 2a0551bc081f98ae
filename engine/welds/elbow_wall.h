#pragma once

// The wall of seed 001's elbow weld as the beam meets it: the straight pipe
// (radius r, axis z_B) below the weld plane z = z_mm, the elbow's torus above
// it (the tube of radius r about the bend circle of radius R_b, bending
// towards azimuth β) to a bend of 90°, and the straight outlet pipe beyond.
// Each surface is the set of points at a fixed distance (the outer or inner
// radius) from the centre line (axis, bend circle, outlet axis), which is C¹
// where the pieces meet, so the distance is a smooth function along a ray.
//
// Toroidal coordinates: for a point x, α is its angle about the centre line
// (from the bend direction e_b; on the straight pipe α = azimuth − β), the
// bend angle t ≥ 0 on the elbow (the tube's centre at t is C − R_b·n_t, with
// C = R_b·e_b + z_mm·e_z the bend centre and n_t = cos t·e_b − sin t·e_z),
// and ρ its distance from the centre line. The weld coordinates of
// weld_part.h follow: s = r·(α + β) (the weld line is the circle of radius r
// at the weld plane, u = α + β), y the arc length along the sweep at α on the
// outer surface (z − z_mm on the straight pipe, (R_b − r·cos α)·t on the
// torus: weld_shapes.cc's sweep), d = r − ρ along the surface normal (the
// torus' normal at (α, t) passes through the tube's centre at t).

#include <Eigen/Core>
#include <optional>

#include "engine/welds/weld_shapes.h"

namespace utcell::welds {

struct ElbowWall {
  double outer_radius_mm = 0.0;
  double inner_radius_mm = 0.0;
  double bend_radius_mm = 0.0;
  double z_mm = 0.0;
  double bend_azimuth_rad = 0.0;
};

/// The wall of an elbow weld with wall thickness `wall_mm` (r − wall inside).
ElbowWall ElbowWallOf(const ElbowWeld& weld, double wall_mm);

/// The bend angle where the elbow ends (a 90° elbow).
inline constexpr double kElbowBendRad = 1.57079632679489661923;

/// Where a point lies relative to the wall's centre line.
struct ElbowPoint {
  int piece = 0;           // 0 the straight pipe, 1 the torus, 2 the outlet
  double alpha_rad = 0.0;  // about the centre line, from e_b, in (−π, π]
  double bend_rad = 0.0;   // 0 on the straight pipe, π/2 on the outlet
  /// Along the centre line beyond the piece's start: z − z_mm (≤ 0) on the
  /// straight pipe, 0 on the torus, the distance past the bend's end on the
  /// outlet.
  double beyond_mm = 0.0;
  double distance_mm = 0.0;  // ρ, from the centre line
  /// Unit vector from the centre line to the point (the outward normal of the
  /// surfaces through it); e_b rotated by α when the point is on the line.
  Eigen::Vector3d radial = Eigen::Vector3d::Zero();
};
ElbowPoint LocateInElbow(const ElbowWall& wall, const Eigen::Vector3d& x);

/// The weld coordinates (s, y, d) of x (s in [0, 2πr)); see above.
Eigen::Vector3d ElbowWeldCoordinates(const ElbowWall& wall,
                                     const Eigen::Vector3d& x);

/// The outer-surface offset y of bend angle `bend_rad` and past-the-bend
/// distance at angle α: (R_b − r·cos α)·t, plus `beyond_mm` on the outlet.
double ElbowOffset(const ElbowWall& wall, const ElbowPoint& point);

/// The distance along the unit direction u from p to where the ray first
/// reaches the inner (inner = true) or outer surface, or nothing: for the
/// inner surface, nothing when the ray leaves through the outer surface first
/// (a chord of the wall) or touches the inner one without crossing. ρ along
/// the ray is sampled every wall/16 (at least 0.05 mm), a minimum of ρ between
/// samples is located by golden section (a grazing ray), the crossing
/// bracketed and refined by safeguarded Newton (dρ/dλ = radial·u) to 1e-9 mm.
/// Searched to 3 outer radii plus 4 walls from p.
std::optional<double> ElbowRayToSurface(const ElbowWall& wall,
                                        const Eigen::Vector3d& p,
                                        const Eigen::Vector3d& u, bool inner);

}  // namespace utcell::welds
