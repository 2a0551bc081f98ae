#pragma once

// A welded pipe part for pulse-echo inspection: the weld line of seed 001
// (weld_shapes.h), the wall the probe rides on, its material, the weld bead
// and heat-affected zone, and defects placed in weld coordinates.
//
// Weld coordinates (s, y, d), all in mm:
//   s  arc length along the weld line on the outer surface, from the weld
//      parameter's start (not the parameter itself);
//   y  offset from the weld centre line, measured as arc length along the
//      sweep curve of seed 001 at s (along +z_B for a circumferential weld,
//      around the pipe, counter-clockwise, for a longitudinal one, along the
//      Eq. 27 ellipse on the main pipe for a branch weld, along the meridian
//      onto the elbow's torus for an elbow weld, y < 0 on its straight pipe);
//      y > 0 is the side the sweeps run to (away from the branch pipe, onto
//      the elbow);
//   d  depth below the outer surface along its inward normal (0 … wall).
// The inner surface is the coaxial cylinder of radius r − wall (for an elbow
// the tube of radius r − wall about the same centre line, elbow_wall.h), so a
// point at depth d lies at distance r − d from the inspected pipe's axis (the
// elbow's centre line) exactly.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "engine/welds/elbow_wall.h"
#include "engine/welds/weld_shapes.h"

namespace utcell::welds {

/// An isotropic wall material with both bulk waves. Units: m/s, kg/m³, dB/mm
/// (amplitude, at attenuation_ref_mhz, power law in f).
struct WallMaterial {
  std::string name;
  double longitudinal_m_per_s = 0.0;
  double shear_m_per_s = 0.0;
  double density_kg_per_m3 = 0.0;
  double longitudinal_db_per_mm = 0.0;
  double shear_db_per_mm = 0.0;
  double attenuation_ref_mhz = 5.0;
  double attenuation_exponent = 1.0;
};

/// "steel" (carbon steel) and "stainless_steel" (austenitic 304/316);
/// values and sources in weld_part.cc. nullptr when unknown.
const WallMaterial* FindWallMaterial(std::string_view name);
std::vector<std::string> WallMaterialNames();

/// Throws InvalidArgument("<prefix>.<member>") for velocities outside
/// 500–12000 m/s or a shear velocity not below longitudinal/√2 (a positive
/// Poisson's ratio), density outside 1000–25000 kg/m³, attenuation outside
/// 0–5 dB/mm, reference 0.1–100 MHz, exponent 0–4.
void ValidateWallMaterial(const WallMaterial& m, std::string_view prefix);

/// A single-V butt weld (the branch: a set-on fillet-less V prepared on the
/// branch side, described the same way). The groove's half width at depth d is
/// root_width/2 + (wall − d)·tan(bevel); the cap covers |y| ≤ cap_width/2 and
/// stands reinforcement_mm proud of the surface (the probe rides outside it);
/// the heat-affected zone extends haz_width_mm beyond each fusion line.
struct WeldBead {
  double cap_width_mm = 20.0;
  double root_width_mm = 2.0;
  double bevel_angle_deg = 30.0;  // from the wall normal
  double reinforcement_mm = 2.0;
  double haz_width_mm = 3.0;
};

struct SideDrilledHole {
  double diameter_mm = 2.4;
  double length_mm = 10.0;  // along the weld, centred on s
};
struct FlatBottomHole {
  double diameter_mm = 3.0;
  /// The flat bottom's normal, in the (y, d) plane, tilted from −d (pointing
  /// up out of the wall) towards +y by this angle: a probe on the +y side with
  /// refracted angle θ sees it face on at tilt = θ.
  double tilt_deg = 60.0;
};
/// A surface-breaking notch normal to y: at the root (from depth wall − height
/// to wall) or the cap (from 0 to height).
struct Notch {
  bool root = true;
  double height_mm = 1.0;
  double length_mm = 10.0;
};
/// Lack of sidewall fusion: a planar reflector lying on the fusion face of
/// `side` (+1 or −1), from depth d (its centre) ± height/2 measured in depth.
struct LackOfFusion {
  int side = 1;
  double height_mm = 2.0;
  double length_mm = 10.0;
};
/// A cluster of `count` spheres of `pore_diameter_mm` inside a ball of
/// `cluster_radius_mm` about the defect's position, placed by `seed`.
struct Porosity {
  int count = 8;
  double pore_diameter_mm = 0.6;
  double cluster_radius_mm = 2.0;
  std::uint64_t seed = 1;
};

using DefectKind = std::variant<SideDrilledHole, FlatBottomHole, Notch,
                                LackOfFusion, Porosity>;

/// A defect at weld coordinates (s, y, d) of its centre. For a notch y is its
/// offset and d is ignored (set by root/cap and height); for a lack of fusion y
/// is ignored (the fusion face at depth d).
struct WeldDefect {
  std::string id;
  double s_mm = 0.0;
  double y_mm = 0.0;
  double d_mm = 0.0;
  DefectKind kind;
};

/// The inspected part: the weld line (circumferential, longitudinal, elbow or
/// branch), the wall the probe rides on (the pipe of `radius_mm` for a
/// circumferential or longitudinal weld, the elbow's torus for an elbow weld,
/// the main pipe of r2 for a branch weld) and its bead.
struct WeldPart {
  WeldShape shape;
  double wall_mm = 10.0;
  WallMaterial material;
  WeldBead bead;
  std::vector<WeldDefect> defects;
};

/// A point's frame on the outer surface at weld coordinates (s, y): position,
/// inward normal, the offset direction (∂/∂y) and the direction completing
/// them, along = n × e_y, signed to point along increasing s. For a branch
/// weld the sweep ellipses do not cross the weld at right angles, so `along`
/// is then not the weld's tangent (∂p/∂s) but the surface direction normal to
/// the sweep (the beam's out-of-plane axis).
struct WeldFrame {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset_dir = Eigen::Vector3d::Zero();
  Eigen::Vector3d along = Eigen::Vector3d::Zero();
};

/// The inspected wall as a cylinder: points at distance in [inner, outer] from
/// the axis through `axis_point` along `axis_dir` (unit).
struct WallCylinder {
  Eigen::Vector3d axis_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_dir = Eigen::Vector3d::UnitZ();
  double outer_radius_mm = 0.0;
  double inner_radius_mm = 0.0;
};

/// The map between weld coordinates and the base frame B for a validated part.
class WeldGeometry {
 public:
  /// Throws InvalidArgument naming the field ("part.wall_mm",
  /// "part.bead.cap_width_mm", "part.shape", …) for an invalid part: wall
  /// 1–100 mm and at most half the radius;
  /// bead widths > 0 with the groove's top (root + 2·wall·tan bevel) within
  /// the cap; bevel 0–60°. Defects are not checked here (ValidateDefects).
  explicit WeldGeometry(const WeldPart& part);

  const WeldPart& part() const { return part_; }
  /// Length of the weld line on the outer surface (a full turn; a
  /// longitudinal weld's length).
  double weld_length_mm() const { return length_mm_; }
  bool closed() const {
    return !std::holds_alternative<LongitudinalWeld>(part_.shape);
  }
  /// The pipe's cylinder (for an elbow weld its straight pipe; the whole wall
  /// is elbow_wall()).
  WallCylinder wall() const { return wall_; }
  bool elbow() const { return std::holds_alternative<ElbowWeld>(part_.shape); }
  /// An elbow weld's wall (straight pipe, torus, outlet); zero otherwise.
  const ElbowWall& elbow_wall() const { return elbow_wall_; }

  /// The weld parameter u of arc length s (s wraps around a closed weld).
  double ParameterAt(double s_mm) const;
  /// The arc length s of weld parameter u ∈ [0, 2π] (the inverse).
  double ArcLengthAt(double u) const;
  /// Frame at (s, y) on the outer surface.
  WeldFrame Frame(double s_mm, double y_mm) const;
  /// The 3-D point of weld coordinates (s, y, d).
  Eigen::Vector3d Point(double s_mm, double y_mm, double d_mm) const;

  /// Half width of the groove (the fusion line's |y|) at depth d.
  double FusionHalfWidth(double d_mm) const;
  /// Whether (y, d) lies in the weld metal (within the fusion lines).
  bool InWeldMetal(double y_mm, double d_mm) const;
  /// Whether (y, d) is in the heat-affected zone (outside the weld metal,
  /// within haz_width of a fusion line).
  bool InHaz(double y_mm, double d_mm) const;
  /// The smallest y a point at depth d may have and still lie in the modelled
  /// wall: −∞ for a circumferential weld, the branch-side fusion line for a
  /// branch weld (beyond it is the branch pipe's bore).
  double MinOffset(double d_mm) const;
  /// The largest offset a point may have and still lie in the modelled wall:
  /// +∞ but for an elbow weld, whose 90° bend ends at (R_b − r)·π/2 on its
  /// inner side (the sweeps' shortest meridian).
  double MaxOffset() const;

 private:
  WeldPart part_;
  Curve curve_;
  double length_mm_ = 0.0;
  WallCylinder wall_;
  ElbowWall elbow_wall_;
  double circle_radius_mm_ = 0.0;  // circumferential and elbow welds
  // s(u) tabulated on a uniform u grid over one turn (branch welds), for a
  // Newton start.
  std::vector<double> s_table_;
  double du_table_ = 0.0;
};

/// A defect reduced to what the echo model needs, in the base frame.
struct Scatterer {
  enum class Kind {
    kSphere,    // radius_mm; point scatterer
    kCylinder,  // side-drilled hole element: radius, axis `dir`, length dl
    kFacet,     // flat element: area, unit normal `dir` (facing the probe side)
  };
  Kind kind = Kind::kSphere;
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();
  double radius_mm = 0.0;
  double size = 0.0;  // kCylinder: length mm; kFacet: area mm²
  int defect = 0;     // index into part.defects
  /// Notches: the corner they make with the surface they break (the facet is
  /// seen through one surface bounce, a corner trap): 0 none, 1 the inner
  /// surface (root), 2 the outer (cap).
  int corner = 0;
};

/// Checks every defect of the part: throws InvalidArgument naming
/// "part.defects[<i>].<member>" when a defect leaves the material (depth ± its
/// extent outside [0, wall], a notch deeper than half the wall, porosity or a
/// lack of fusion outside the weld metal / off the fusion face, s outside the
/// weld, offset beyond the modelled wall), has a non-positive size, more than
/// kMaxPores pores, or a duplicate id.
inline constexpr int kMaxPores = 200;
void ValidateDefects(const WeldGeometry& geometry);

/// The defects as scatterers, flat ones cut into facets no wider than
/// `element_mm` (a fraction of the wavelength) and side-drilled holes into
/// elements of that length. Throws InvalidArgument("element_mm") unless
/// 0.01 <= element_mm <= 5 and Infeasible("part.defects") beyond
/// `max_scatterers` elements in all.
std::vector<Scatterer> DiscretizeDefects(const WeldGeometry& geometry,
                                         double element_mm,
                                         std::size_t max_scatterers);

}  // namespace utcell::welds
