#pragma once

// Distance functions between the primitives the cell checks use: capsules
// (robot links, the extension arm, probes), axis-aligned boxes (box walls, a
// plate and its fixture, in the part frame W) and a thick-walled cylinder
// along W z (the tube, optionally closed at z = 0 by a cap).
//
// All distances are signed clearances in mm: the gap between the surfaces,
// negative when the solids overlap (then a penetration depth, exact for
// capsule–capsule and capsule–box, a bound for the tube's inner corner).
// The functions never allocate and never throw; inputs are assumed finite.

#include <Eigen/Core>

namespace utcell::cell {

/// A segment a → b swept by a ball of radius_mm (mm, in whatever frame the
/// caller works in).
struct Capsule {
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  double radius_mm = 0;
};

/// An axis-aligned box [lo, hi] (mm).
struct Aabb {
  Eigen::Vector3d lo = Eigen::Vector3d::Zero();
  Eigen::Vector3d hi = Eigen::Vector3d::Zero();
};

/// A tube along z: material where inner_radius ≤ r ≤ outer_radius and
/// 0 ≤ z ≤ length, plus, when closed_at_z0, a cap r ≤ outer_radius,
/// 0 ≤ z ≤ cap_thickness.
struct TubeShell {
  double inner_radius_mm = 0;
  double outer_radius_mm = 0;
  double length_mm = 0;
  bool closed_at_z0 = false;
  double cap_thickness_mm = 0;
};

/// Shortest distance between the segments [p0, p1] and [q0, q1] (mm); handles
/// degenerate (point) and parallel segments.
double SegmentSegmentDistance(const Eigen::Vector3d& p0,
                              const Eigen::Vector3d& p1,
                              const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1);

/// Signed distance of a point to a box (negative inside: minus the depth).
double PointAabbSignedDistance(const Eigen::Vector3d& p, const Aabb& box);

/// Signed distance of a point to the tube shell (exact outside the material;
/// inside, minus the depth to the nearest face of the wall or cap).
double PointTubeSignedDistance(const Eigen::Vector3d& p, const TubeShell& tube);

/// Clearance between two capsules (exact).
double CapsuleCapsuleClearance(const Capsule& c1, const Capsule& c2);

/// Clearance between a capsule and a box. The signed distance to a convex
/// solid is convex along a segment, so a golden-section search finds its
/// minimum; the result is within 1e-6 of the segment length of the exact one.
double CapsuleAabbClearance(const Capsule& c, const Aabb& box);

/// Clearance between a capsule and the tube shell: the minimum of
/// PointTubeSignedDistance along the segment, exact (within rounding) inside
/// the material too, less the radius. The shell's distance is not convex along
/// a segment; it is piecewise of closed form, and the minimum is taken over
/// the points where a piece can have it (collision.cc). Never throws.
double CapsuleTubeClearance(const Capsule& c, const TubeShell& tube);

/// A lower bound of the clearance between a capsule and a box, from the
/// capsule's bounding sphere; cheap broad phase.
double CapsuleAabbLowerBound(const Capsule& c, const Aabb& box);

/// A lower bound of the clearance between a capsule and the tube shell: the
/// shell's signed distance is 1-Lipschitz, so no point of the segment is
/// nearer than the distance at its centre less half its length; and a
/// segment all inside the bore's radius (or all outside the tube's) is no
/// nearer than its farthest (nearest) point from the axis is radially, which
/// is close to the clearance of a bar in the bore (collision.cc).
double CapsuleTubeLowerBound(const Capsule& c, const TubeShell& tube);

/// Lower bound of capsule–capsule clearance from bounding spheres.
double CapsuleCapsuleLowerBound(const Capsule& c1, const Capsule& c2);

/// What CapsuleCapsuleLowerBound needs of a capsule, computed once for the
/// loops that bound each capsule against many.
struct CapsuleSphere {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  double half_length_mm = 0;
  double radius_mm = 0;
};
CapsuleSphere SphereOf(const Capsule& c);
/// The same value as CapsuleCapsuleLowerBound of the two capsules, bit for
/// bit.
double CapsuleCapsuleLowerBound(const CapsuleSphere& s1,
                                const CapsuleSphere& s2);

}  // namespace utcell::cell
