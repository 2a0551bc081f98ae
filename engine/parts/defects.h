#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "engine/parts/surface.h"

namespace utcell::parts {

enum class DefectType { kDisc, kPolygon, kFlatBottomHole };

/// Ground-truth defect on a named surface, described in that surface's (u, v),
/// mm. disc: a thin circular inclusion at depth_mm below the surface (depth 0 =
/// taped on the surface, as in seed 000 §5.2). polygon: the same with a
/// polygonal outline (a triangle is a polygon). flat_bottom_hole: a hole of
/// diameter_mm from the scanned surface down to depth_mm (seed 000 §5.3: 10 mm
/// deep holes). transmission: pressure transmission factor through the defect,
/// 0 = air gap.
struct Defect {
  DefectType type = DefectType::kDisc;
  std::string surface;
  Eigen::Vector2d center_mm = Eigen::Vector2d::Zero();  // disc, FBH
  double diameter_mm = 0.0;                             // disc, FBH
  std::vector<Eigen::Vector2d> vertices_mm;             // polygon
  double depth_mm = 0.0;
  double transmission = 0.0;
};

/// "disc", "polygon", "flat_bottom_hole"; the inverse returns false when
/// unknown.
const char* DefectTypeName(DefectType t);
bool ParseDefectType(const std::string& name, DefectType& out);

/// Throws InvalidArgument(field_prefix + ".<member>", ...) unless: diameter > 0
/// (disc, FBH); the disc or polygon lies inside the surface bounds (periodic v
/// exempt); polygon has ≥ 3 finite vertices, area > 0 and no self-intersection;
/// 0 ≤ depth < wall thickness (FBH: 0 < depth); transmission ∈ [0, 1].
/// field_prefix is e.g. "defects[2]".
void ValidateDefect(const Defect& d, const Surface& surface,
                    const std::string& field_prefix);

/// True when polygon edges (i, i+1) and (j, j+1) of non-adjacent pairs never
/// touch: a simple polygon.
bool IsSimplePolygon(const std::vector<Eigen::Vector2d>& vertices);
/// Signed area (counter-clockwise positive), mm².
double PolygonArea(const std::vector<Eigen::Vector2d>& vertices);

/// The defect's bounding circle in (u, v): center and radius (mm).
void BoundingCircle(const Defect& d, Eigen::Vector2d& center_mm,
                    double& radius_mm);

/// Whether (u, v) lies inside the defect's outline (periodic v of `b` wraps).
bool ContainsUv(const Defect& d, const UvBounds& b, double u_mm, double v_mm);

}  // namespace utcell::parts
