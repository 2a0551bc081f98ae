#include "engine/parts/defects.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::parts {
namespace {

using Eigen::Vector2d;

double Cross(const Vector2d& a, const Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// Whether closed segments pq and rs share a point (collinear overlaps
// included).
bool SegmentsTouch(const Vector2d& p, const Vector2d& q, const Vector2d& r,
                   const Vector2d& s) {
  const double d1 = Cross(q - p, r - p), d2 = Cross(q - p, s - p);
  const double d3 = Cross(s - r, p - r), d4 = Cross(s - r, q - r);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) &&
      ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0))) {
    return true;
  }
  const auto on = [](const Vector2d& a, const Vector2d& b, const Vector2d& c,
                     double d) {
    return d == 0 && std::min(a.x(), b.x()) <= c.x() &&
           c.x() <= std::max(a.x(), b.x()) && std::min(a.y(), b.y()) <= c.y() &&
           c.y() <= std::max(a.y(), b.y());
  };
  return on(p, q, r, d1) || on(p, q, s, d2) || on(r, s, p, d3) ||
         on(r, s, q, d4);
}

void RequireInside(const UvBounds& b, const Vector2d& c, double r,
                   const std::string& field) {
  const bool u_ok =
      c.x() - r >= b.u_min_mm - 1e-9 && c.x() + r <= b.u_max_mm + 1e-9;
  const bool v_ok = b.v_periodic ? std::isfinite(c.y())
                                 : c.y() - r >= b.v_min_mm - 1e-9 &&
                                       c.y() + r <= b.v_max_mm + 1e-9;
  if (!u_ok || !v_ok) {
    throw InvalidArgument(
        field, "(" + FormatNumber(c.x()) + ", " + FormatNumber(c.y()) +
                   ") mm with radius " + FormatNumber(r) +
                   " mm does not fit inside the surface (u in [" +
                   FormatNumber(b.u_min_mm) + ", " + FormatNumber(b.u_max_mm) +
                   "], v in [" + FormatNumber(b.v_min_mm) + ", " +
                   FormatNumber(b.v_max_mm) + "] mm)");
  }
}

}  // namespace

const char* DefectTypeName(DefectType t) {
  switch (t) {
    case DefectType::kDisc:
      return "disc";
    case DefectType::kPolygon:
      return "polygon";
    case DefectType::kFlatBottomHole:
      return "flat_bottom_hole";
  }
  return "disc";
}

bool ParseDefectType(const std::string& name, DefectType& out) {
  for (DefectType t :
       {DefectType::kDisc, DefectType::kPolygon, DefectType::kFlatBottomHole}) {
    if (name == DefectTypeName(t)) {
      out = t;
      return true;
    }
  }
  return false;
}

double PolygonArea(const std::vector<Vector2d>& v) {
  double twice = 0.0;
  for (std::size_t i = 0; i < v.size(); ++i) {
    twice += Cross(v[i], v[(i + 1) % v.size()]);
  }
  return 0.5 * twice;
}

bool IsSimplePolygon(const std::vector<Vector2d>& v) {
  const std::size_t n = v.size();
  if (n < 3) return false;
  for (std::size_t i = 0; i < n; ++i) {
    if (v[i] == v[(i + 1) % n]) return false;  // repeated vertex
    for (std::size_t j = i + 1; j < n; ++j) {
      const bool adjacent = j == i + 1 || (i == 0 && j == n - 1);
      if (adjacent) {
        // Adjacent edges may only share their common vertex: they must not fold
        // back onto each other.
        const std::size_t a = j == i + 1 ? i : j, b = (a + 1) % n,
                          c = (b + 1) % n;
        const Vector2d e1 = v[b] - v[a], e2 = v[c] - v[b];
        if (Cross(e1, e2) == 0 && e1.dot(e2) < 0) return false;
        continue;
      }
      if (SegmentsTouch(v[i], v[(i + 1) % n], v[j], v[(j + 1) % n]))
        return false;
    }
  }
  return true;
}

void BoundingCircle(const Defect& d, Vector2d& center, double& radius) {
  if (d.type != DefectType::kPolygon || d.vertices_mm.empty()) {
    center = d.center_mm;
    radius = 0.5 * d.diameter_mm;
    return;
  }
  Eigen::AlignedBox2d box;
  box.setEmpty();
  for (const Vector2d& p : d.vertices_mm) box.extend(p);
  center = box.center();
  radius = 0.0;
  for (const Vector2d& p : d.vertices_mm) {
    radius = std::max(radius, (p - center).norm());
  }
}

bool ContainsUv(const Defect& d, const UvBounds& b, double u, double v) {
  Vector2d c;
  double r;
  BoundingCircle(d, c, r);
  double dv = v - c.y();
  if (b.v_periodic) {
    const double period = b.v_max_mm - b.v_min_mm;
    dv -= period * std::round(dv / period);  // nearest copy of the defect
  }
  const Vector2d q(u, c.y() + dv);
  if (d.type != DefectType::kPolygon) return (q - c).squaredNorm() <= r * r;
  // Even-odd rule.
  bool inside = false;
  const auto& p = d.vertices_mm;
  for (std::size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    if ((p[i].y() > q.y()) != (p[j].y() > q.y()) &&
        q.x() <
            (p[j].x() - p[i].x()) * (q.y() - p[i].y()) / (p[j].y() - p[i].y()) +
                p[i].x()) {
      inside = !inside;
    }
  }
  return inside;
}

void ValidateDefect(const Defect& d, const Surface& surface,
                    const std::string& prefix) {
  const UvBounds b = surface.bounds();
  if (d.type == DefectType::kPolygon) {
    if (d.vertices_mm.size() < 3) {
      throw InvalidArgument(prefix + ".vertices_mm",
                            "a polygon needs at least 3 vertices, got " +
                                std::to_string(d.vertices_mm.size()));
    }
    for (std::size_t i = 0; i < d.vertices_mm.size(); ++i) {
      const std::string field =
          prefix + ".vertices_mm[" + std::to_string(i) + "]";
      if (!d.vertices_mm[i].allFinite()) {
        throw InvalidArgument(field, "vertex coordinates must be finite");
      }
      RequireInside(b, d.vertices_mm[i], 0.0, field);
    }
    if (!(std::abs(PolygonArea(d.vertices_mm)) > 1e-9)) {
      throw InvalidArgument(prefix + ".vertices_mm",
                            "the polygon has zero area (collinear vertices)");
    }
    if (!IsSimplePolygon(d.vertices_mm)) {
      throw InvalidArgument(prefix + ".vertices_mm",
                            "the polygon intersects itself; list its vertices "
                            "in order around the outline");
    }
  } else {
    if (!std::isfinite(d.diameter_mm) || d.diameter_mm <= 0.0) {
      throw InvalidArgument(prefix + ".diameter_mm",
                            "diameter_mm = " + FormatNumber(d.diameter_mm) +
                                " must be a finite length > 0 mm");
    }
    if (!d.center_mm.allFinite()) {
      throw InvalidArgument(prefix + ".center_mm", "center must be finite");
    }
    RequireInside(b, d.center_mm, 0.5 * d.diameter_mm, prefix + ".center_mm");
  }
  const double wall = surface.wall_thickness_mm();
  const bool fbh = d.type == DefectType::kFlatBottomHole;
  if (!std::isfinite(d.depth_mm) || d.depth_mm < 0.0 || d.depth_mm >= wall ||
      (fbh && d.depth_mm <= 0.0)) {
    throw InvalidArgument(
        prefix + ".depth_mm",
        "depth_mm = " + FormatNumber(d.depth_mm) + " must lie in " +
            (fbh ? "(0" : "[0") + ", " + FormatNumber(wall) +
            ") mm: inside the wall of surface '" + surface.name() + "'");
  }
  if (!(d.transmission >= 0.0 && d.transmission <= 1.0)) {
    throw InvalidArgument(prefix + ".transmission",
                          "transmission = " + FormatNumber(d.transmission) +
                              " must be a pressure factor in [0, 1]");
  }
}

}  // namespace utcell::parts
