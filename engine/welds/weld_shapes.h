#pragma once

// The four pipe-weld geometries of seed 001 (Fig. 1) in the manipulator base
// frame B (z_B = axis of the pipe the manipulator rides on, lengths in mm).
// Each gives its weld line u ↦ p(u) and, for meandering motion, the sweep curve
// v ↦ p(v) across the weld at weld parameter u, starting on the weld at v =
// SweepStart(u) and running away from it. Normals are the inward unit normals
// of the surface the probe rides on.

#include <variant>

#include "engine/welds/arc_length.h"

namespace utcell::welds {

/// Circle of radius r at height z around z_B; u = azimuth (rad); sweeps run
/// along +z_B (v = mm from the weld; a negative sweep offset crosses the weld).
struct CircumferentialWeld {
  double radius_mm = 0.0;
  double z_mm = 0.0;
};

/// Line along z_B on the pipe of radius r at azimuth α from z_start; u = mm
/// along the weld; sweeps run around the pipe (v = mm of arc, counter-clockwise
/// about z_B).
struct LongitudinalWeld {
  double radius_mm = 0.0;
  double azimuth_rad = 0.0;
  double z_start_mm = 0.0;
  double length_mm = 0.0;
};

/// The weld between the straight pipe (radius r, axis z_B) and an elbow of bend
/// radius R_b starting at height z and bending towards azimuth β; u = azimuth
/// (rad); sweeps follow the meridian at that azimuth (v = mm, v > 0 onto the
/// elbow, v < 0 along the straight pipe).
struct ElbowWeld {
  double radius_mm = 0.0;
  double bend_radius_mm = 0.0;
  double z_mm = 0.0;
  double bend_azimuth_rad = 0.0;
};

/// Seed 001 Eq. 19: the branch pipe V1 (radius r1, axis z_B) meets the main
/// pipe V2 (radius r2 ≥ r1, axis horizontal at height z0k, turned by γ about
/// z_B); u = φ of Eq. 19. Sweeps are the ellipses of Eq. 27 on V2 (v = ψ),
/// running away from V1.
struct BranchWeld {
  double r1_mm = 0.0;
  double r2_mm = 0.0;
  double z0k_mm = 0.0;
  double gamma_rad = 0.0;
};

using WeldShape =
    std::variant<CircumferentialWeld, LongitudinalWeld, ElbowWeld, BranchWeld>;

/// Throws utcell::InvalidArgument naming the field ("weld.r1_mm", …) for a
/// geometry that does not exist (non-positive radius, r1 > r2, bend radius ≤
/// radius, …).
void ValidateWeld(const WeldShape& weld);

/// The weld line. Requires a valid weld.
Curve WeldCurve(const WeldShape& weld);

/// The default weld parameter range [begin, end] (a full turn for closed welds,
/// the weld length for the longitudinal one) and whether the weld closes on
/// itself.
struct WeldRange {
  double begin = 0.0;
  double end = 0.0;
  bool closed = false;
};
WeldRange DefaultWeldRange(const WeldShape& weld);

/// The sweep curve at weld parameter u and its parameter on the weld line.
Curve SweepCurve(const WeldShape& weld, double u);
double SweepStart(const WeldShape& weld, double u);

/// Seed 001 Eq. 19 and its derivatives in φ (branch weld line, γ included).
CurvePoint BranchWeldPoint(const BranchWeld& w, double phi_rad);
/// Seed 001 Eq. 27 at sweep position φ and ellipse parameter ψ. The ellipse
/// degenerates into a straight generator of V2 at cos φ = 0 (b = ∞); |cos φ| is
/// held ≥ 1e-12 there, a curvature error below 1e-9 mm over a metre.
CurvePoint BranchSweepPoint(const BranchWeld& w, double phi_rad,
                            double psi_rad);

}  // namespace utcell::welds
