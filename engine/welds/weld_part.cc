#include "engine/welds/weld_part.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <set>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::welds {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr int kTableSteps = 2048;

using Eigen::Vector3d;

// Standard NDT table values (Krautkrämer, Ultrasonic Testing of Materials,
// 4th ed., Table A; ASNT NDT Handbook vol. 7). Attenuation is not a material
// constant (grain size, heat treatment): the figures are typical, assumed.
const std::array<WallMaterial, 2>& Library() {
  static const std::array<WallMaterial, 2> library = {{
      // Carbon steel: cL 5920, cT 3230 m/s, 7850 kg/m³; fine-grained plate
      // about 0.004 dB/mm (L) and 0.01 dB/mm (T) at 5 MHz, linear in f.
      {"steel", 5920.0, 3230.0, 7850.0, 0.004, 0.01, 5.0, 1.0},
      // Austenitic stainless (304/316): cL 5790, cT 3100 m/s, 7900 kg/m³;
      // coarser grain: 0.02 dB/mm (L), 0.04 dB/mm (T) at 5 MHz, growing as
      // f² (stochastic scattering).
      {"stainless_steel", 5790.0, 3100.0, 7900.0, 0.02, 0.04, 5.0, 2.0},
  }};
  return library;
}

std::string Field(std::string_view prefix, std::string_view member) {
  std::string f(prefix);
  f += '.';
  f += member;
  return f;
}

// Splitmix64: the porosity cluster's deterministic positions.
std::uint64_t SplitMix(std::uint64_t* state) {
  std::uint64_t z = (*state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
double Uniform(std::uint64_t* state) {
  return (static_cast<double>(SplitMix(state) >> 11) + 0.5) * 0x1.0p-53;
}

// Pore centres in (s, y, d) offsets from the cluster centre, uniform in the
// ball, at least a diameter apart where the ball has room (rejection, bounded).
std::vector<Vector3d> PoreOffsets(const Porosity& p) {
  std::uint64_t state = p.seed;
  std::vector<Vector3d> out;
  const double r = std::max(0.0, p.cluster_radius_mm - p.pore_diameter_mm / 2);
  for (int attempt = 0; static_cast<int>(out.size()) < p.count; ++attempt) {
    const Vector3d q(2 * Uniform(&state) - 1, 2 * Uniform(&state) - 1,
                     2 * Uniform(&state) - 1);
    if (q.squaredNorm() > 1.0) continue;
    const Vector3d c = r * q;
    bool apart = true;
    if (attempt < 100 * p.count) {
      for (const Vector3d& o : out) {
        if ((o - c).norm() < p.pore_diameter_mm) apart = false;
      }
    }
    if (apart) out.push_back(c);
  }
  return out;
}

std::string DefectField(int i, std::string_view member) {
  std::string f = "part.defects[" + std::to_string(i) + "]";
  if (!member.empty()) {
    f += '.';
    f += member;
  }
  return f;
}

}  // namespace

const WallMaterial* FindWallMaterial(std::string_view name) {
  if (name == "stainless") name = "stainless_steel";
  for (const WallMaterial& m : Library()) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

std::vector<std::string> WallMaterialNames() {
  std::vector<std::string> names;
  for (const WallMaterial& m : Library()) names.push_back(m.name);
  return names;
}

void ValidateWallMaterial(const WallMaterial& m, std::string_view prefix) {
  RequireInRange(m.longitudinal_m_per_s, 500.0, 12000.0,
                 Field(prefix, "longitudinal_m_per_s"), "m/s");
  RequireInRange(m.shear_m_per_s, 500.0, 12000.0,
                 Field(prefix, "shear_m_per_s"), "m/s");
  Require(m.shear_m_per_s < m.longitudinal_m_per_s / std::sqrt(2.0),
          Field(prefix, "shear_m_per_s"), [&] {
            return ValueMessage("shear_m_per_s", m.shear_m_per_s,
                                " m/s must be below longitudinal/sqrt(2) (a "
                                "positive Poisson's ratio)");
          });
  RequireInRange(m.density_kg_per_m3, 1000.0, 25000.0,
                 Field(prefix, "density_kg_per_m3"), "kg/m3");
  RequireInRange(m.longitudinal_db_per_mm, 0.0, 5.0,
                 Field(prefix, "longitudinal_db_per_mm"), "dB/mm");
  RequireInRange(m.shear_db_per_mm, 0.0, 5.0, Field(prefix, "shear_db_per_mm"),
                 "dB/mm");
  RequireInRange(m.attenuation_ref_mhz, 0.1, 100.0,
                 Field(prefix, "attenuation_ref_mhz"), "MHz");
  RequireInRange(m.attenuation_exponent, 0.0, 4.0,
                 Field(prefix, "attenuation_exponent"));
}

WeldGeometry::WeldGeometry(const WeldPart& part) : part_(part) {
  const bool circ = std::holds_alternative<CircumferentialWeld>(part.shape);
  const auto* longitudinal = std::get_if<LongitudinalWeld>(&part.shape);
  const auto* elbow = std::get_if<ElbowWeld>(&part.shape);
  ValidateWeld(part.shape);
  ValidateWallMaterial(part.material, "part.material");
  const double r = circ ? std::get<CircumferentialWeld>(part.shape).radius_mm
                   : longitudinal ? longitudinal->radius_mm
                   : elbow        ? elbow->radius_mm
                                  : std::get<BranchWeld>(part.shape).r2_mm;
  RequireInRange(part.wall_mm, 1.0, 100.0, "part.wall_mm", "mm");
  Require(part.wall_mm <= 0.5 * r, "part.wall_mm", [&] {
    return ValueMessage(
        "wall_mm", part.wall_mm,
        " mm must be at most half the inspected pipe's radius " +
            FormatNumber(r) + " mm");
  });
  const WeldBead& b = part.bead;
  RequireInRange(b.bevel_angle_deg, 0.0, 60.0, "part.bead.bevel_angle_deg",
                 "deg");
  RequireInRange(b.root_width_mm, 0.0, 50.0, "part.bead.root_width_mm", "mm");
  RequireInRange(b.reinforcement_mm, 0.0, 10.0, "part.bead.reinforcement_mm",
                 "mm");
  RequireInRange(b.haz_width_mm, 0.0, 50.0, "part.bead.haz_width_mm", "mm");
  const double top =
      b.root_width_mm + 2.0 * part.wall_mm * std::tan(b.bevel_angle_deg * kDeg);
  RequireInRange(b.cap_width_mm, top, 200.0, "part.bead.cap_width_mm", "mm");

  curve_ = WeldCurve(part.shape);
  if (longitudinal) {
    // u is mm along the weld, the sweeps' v mm of arc: no tables.
    length_mm_ = longitudinal->length_mm;
    wall_ = {Vector3d::Zero(), Vector3d::UnitZ(), longitudinal->radius_mm,
             longitudinal->radius_mm - part.wall_mm};
  } else if (circ) {
    const auto& w = std::get<CircumferentialWeld>(part.shape);
    length_mm_ = 2.0 * kPi * w.radius_mm;
    circle_radius_mm_ = w.radius_mm;
    wall_ = {Vector3d::Zero(), Vector3d::UnitZ(), w.radius_mm,
             w.radius_mm - part.wall_mm};
  } else if (elbow) {
    // The weld line is the straight pipe's circle at the weld plane.
    length_mm_ = 2.0 * kPi * elbow->radius_mm;
    circle_radius_mm_ = elbow->radius_mm;
    wall_ = {Vector3d::Zero(), Vector3d::UnitZ(), elbow->radius_mm,
             elbow->radius_mm - part.wall_mm};
    elbow_wall_ = ElbowWallOf(*elbow, part.wall_mm);
  } else {
    const auto& w = std::get<BranchWeld>(part.shape);
    wall_ = {Vector3d(0, 0, w.z0k_mm),
             Vector3d(-std::sin(w.gamma_rad), std::cos(w.gamma_rad), 0.0),
             w.r2_mm, w.r2_mm - part.wall_mm};
    du_table_ = 2.0 * kPi / kTableSteps;
    s_table_.resize(kTableSteps + 1);
    s_table_[0] = 0.0;
    for (int i = 0; i < kTableSteps; ++i) {
      s_table_[i + 1] =
          s_table_[i] + ArcLength(curve_, i * du_table_, (i + 1) * du_table_);
    }
    length_mm_ = s_table_.back();
  }
}

double WeldGeometry::ParameterAt(double s_mm) const {
  if (std::holds_alternative<LongitudinalWeld>(part_.shape)) return s_mm;
  double s = std::fmod(s_mm, length_mm_);
  if (s < 0.0) s += length_mm_;
  if (s_table_.empty()) return s / circle_radius_mm_;
  const auto it = std::upper_bound(s_table_.begin(), s_table_.end(), s);
  const int i = std::clamp(static_cast<int>(it - s_table_.begin()) - 1, 0,
                           kTableSteps - 1);
  const double u0 = i * du_table_;
  // Newton on s_table[i] + ∫_{u0}^{u} |p'| = s, bracketed in the step.
  double u = u0 + du_table_ * (s - s_table_[i]) /
                      std::max(1e-300, s_table_[i + 1] - s_table_[i]);
  for (int k = 0; k < 8; ++k) {
    const double f = s_table_[i] + ArcLength(curve_, u0, u) - s;
    const double speed = curve_.eval(u).dp.norm();
    const double step = f / speed;
    u = std::clamp(u - step, u0, u0 + du_table_);
    if (std::abs(f) < 1e-10) break;
  }
  return u;
}

double WeldGeometry::ArcLengthAt(double u) const {
  if (std::holds_alternative<LongitudinalWeld>(part_.shape)) return u;
  if (s_table_.empty()) return u * circle_radius_mm_;
  const int i = std::clamp(static_cast<int>(std::floor(u / du_table_)), 0,
                           kTableSteps - 1);
  return s_table_[i] + ArcLength(curve_, i * du_table_, u);
}

WeldFrame WeldGeometry::Frame(double s_mm, double y_mm) const {
  const double u = ParameterAt(s_mm);
  WeldFrame f;
  if (const auto* cw = std::get_if<CircumferentialWeld>(&part_.shape)) {
    const Vector3d e(std::cos(u), std::sin(u), 0.0);
    f.p = cw->radius_mm * e + Vector3d(0, 0, cw->z_mm + y_mm);
    f.normal = -e;
    f.offset_dir = Vector3d::UnitZ();
    f.along = f.normal.cross(f.offset_dir);
    return f;
  }
  const Curve sweep = SweepCurve(part_.shape, u);
  const double v0 = SweepStart(part_.shape, u);
  // The longitudinal and elbow sweeps' v is already mm of arc.
  const bool arc = std::holds_alternative<LongitudinalWeld>(part_.shape) ||
                   std::holds_alternative<ElbowWeld>(part_.shape);
  const double v =
      arc ? v0 + y_mm
      : y_mm == 0.0
          ? v0
          : AdvanceByArcLength(sweep, v0, y_mm, 1.0, Reparametrization::kExact);
  const CurvePoint c = sweep.eval(v);
  f.p = c.p;
  f.normal = c.normal.normalized();
  f.offset_dir = c.dp.normalized();
  f.along = f.normal.cross(f.offset_dir).normalized();
  if (f.along.dot(curve_.eval(u).dp) < 0.0) f.along = -f.along;
  return f;
}

Vector3d WeldGeometry::Point(double s_mm, double y_mm, double d_mm) const {
  const WeldFrame f = Frame(s_mm, y_mm);
  return f.p + d_mm * f.normal;
}

double WeldGeometry::FusionHalfWidth(double d_mm) const {
  const double d = std::clamp(d_mm, 0.0, part_.wall_mm);
  return 0.5 * part_.bead.root_width_mm +
         (part_.wall_mm - d) * std::tan(part_.bead.bevel_angle_deg * kDeg);
}

bool WeldGeometry::InWeldMetal(double y_mm, double d_mm) const {
  return d_mm >= 0.0 && d_mm <= part_.wall_mm &&
         std::abs(y_mm) <= FusionHalfWidth(d_mm);
}

bool WeldGeometry::InHaz(double y_mm, double d_mm) const {
  if (d_mm < 0.0 || d_mm > part_.wall_mm) return false;
  const double w = FusionHalfWidth(d_mm);
  return std::abs(y_mm) > w && std::abs(y_mm) <= w + part_.bead.haz_width_mm;
}

double WeldGeometry::MinOffset(double d_mm) const {
  if (std::holds_alternative<BranchWeld>(part_.shape)) {
    return -FusionHalfWidth(d_mm);
  }
  return -std::numeric_limits<double>::infinity();
}

double WeldGeometry::MaxOffset() const {
  if (elbow()) {
    return (elbow_wall_.bend_radius_mm - elbow_wall_.outer_radius_mm) *
           kElbowBendRad;
  }
  return std::numeric_limits<double>::infinity();
}

void ValidateDefects(const WeldGeometry& g) {
  const WeldPart& part = g.part();
  const double wall = part.wall_mm;
  std::set<std::string> ids;
  for (int i = 0; i < static_cast<int>(part.defects.size()); ++i) {
    const WeldDefect& d = part.defects[i];
    Require(!d.id.empty() && ids.insert(d.id).second, DefectField(i, "id"),
            [&] {
              return "defect id '" + d.id + "' must be non-empty and unique";
            });
    RequireInRange(d.s_mm, 0.0, g.weld_length_mm(), DefectField(i, "s_mm"),
                   "mm");
    RequireFinite(d.y_mm, DefectField(i, "y_mm"));
    RequireFinite(d.d_mm, DefectField(i, "d_mm"));
    auto inside = [&](double y, double depth_lo, double depth_hi,
                      std::string_view member) {
      Require(depth_lo >= 0.0 && depth_hi <= wall, DefectField(i, member), [&] {
        return "defect '" + d.id + "' spans depths " + FormatNumber(depth_lo) +
               " to " + FormatNumber(depth_hi) +
               " mm, outside the wall (0 to " + FormatNumber(wall) + " mm)";
      });
      Require(y >= g.MinOffset(depth_lo) && y >= g.MinOffset(depth_hi),
              DefectField(i, "y_mm"), [&] {
                return "defect '" + d.id + "' at offset " + FormatNumber(y) +
                       " mm lies beyond the branch-side fusion line, in the "
                       "branch pipe's bore";
              });
      Require(y <= g.MaxOffset(), DefectField(i, "y_mm"), [&] {
        return "defect '" + d.id + "' at offset " + FormatNumber(y) +
               " mm lies beyond the elbow's 90-degree bend (" +
               FormatNumber(g.MaxOffset()) + " mm on its inner side)";
      });
    };
    std::visit(
        [&](const auto& k) {
          using T = std::decay_t<decltype(k)>;
          if constexpr (std::is_same_v<T, SideDrilledHole>) {
            RequireInRange(k.diameter_mm, 0.2, 10.0,
                           DefectField(i, "diameter_mm"), "mm");
            RequireInRange(k.length_mm, 0.5, 200.0, DefectField(i, "length_mm"),
                           "mm");
            inside(d.y_mm, d.d_mm - k.diameter_mm / 2,
                   d.d_mm + k.diameter_mm / 2, "d_mm");
          } else if constexpr (std::is_same_v<T, FlatBottomHole>) {
            RequireInRange(k.diameter_mm, 0.2, 10.0,
                           DefectField(i, "diameter_mm"), "mm");
            RequireInRange(k.tilt_deg, -90.0, 90.0, DefectField(i, "tilt_deg"),
                           "deg");
            const double half = 0.5 * k.diameter_mm;
            inside(d.y_mm, d.d_mm - half, d.d_mm + half, "d_mm");
          } else if constexpr (std::is_same_v<T, Notch>) {
            RequireInRange(k.height_mm, 0.1, 0.5 * wall,
                           DefectField(i, "height_mm"), "mm");
            RequireInRange(k.length_mm, 0.5, 200.0, DefectField(i, "length_mm"),
                           "mm");
            const double lo = k.root ? wall - k.height_mm : 0.0;
            inside(d.y_mm, lo, lo + k.height_mm, "height_mm");
          } else if constexpr (std::is_same_v<T, LackOfFusion>) {
            Require(k.side == 1 || k.side == -1, DefectField(i, "side"), [&] {
              return std::string("side must be +1 or -1 (the fusion face)");
            });
            RequireInRange(k.height_mm, 0.2, wall, DefectField(i, "height_mm"),
                           "mm");
            RequireInRange(k.length_mm, 0.5, 200.0, DefectField(i, "length_mm"),
                           "mm");
            const double y = k.side * g.FusionHalfWidth(d.d_mm);
            inside(y, d.d_mm - k.height_mm / 2, d.d_mm + k.height_mm / 2,
                   "d_mm");
          } else {
            RequireInRange(k.count, 1, kMaxPores, DefectField(i, "count"));
            RequireInRange(k.pore_diameter_mm, 0.1, 5.0,
                           DefectField(i, "pore_diameter_mm"), "mm");
            RequireInRange(k.cluster_radius_mm, k.pore_diameter_mm / 2, 20.0,
                           DefectField(i, "cluster_radius_mm"), "mm");
            const double r = k.cluster_radius_mm;
            Require(g.InWeldMetal(d.y_mm - r, d.d_mm - r) &&
                        g.InWeldMetal(d.y_mm + r, d.d_mm - r) &&
                        g.InWeldMetal(d.y_mm - r, d.d_mm + r) &&
                        g.InWeldMetal(d.y_mm + r, d.d_mm + r),
                    DefectField(i, "cluster_radius_mm"), [&] {
                      return "porosity '" + d.id +
                             "' must lie in the weld metal: its cluster of "
                             "radius " +
                             FormatNumber(r) + " mm at offset " +
                             FormatNumber(d.y_mm) + " mm, depth " +
                             FormatNumber(d.d_mm) +
                             " mm crosses a fusion line "
                             "or a surface";
                    });
          }
        },
        d.kind);
  }
}

std::vector<Scatterer> DiscretizeDefects(const WeldGeometry& g,
                                         double element_mm,
                                         std::size_t max_scatterers) {
  RequireInRange(element_mm, 0.01, 5.0, "element_mm", "mm");
  const WeldPart& part = g.part();
  std::vector<Scatterer> out;
  auto check = [&] {
    if (out.size() > max_scatterers) {
      throw Infeasible("part.defects", "the defects make more than " +
                                           std::to_string(max_scatterers) +
                                           " scatterer elements at " +
                                           FormatNumber(element_mm) +
                                           " mm; use fewer or smaller defects");
    }
  };
  auto count = [&](double length) {
    return std::max(1, static_cast<int>(std::ceil(length / element_mm)));
  };
  // A rectangle following the weld over [s − len/2, s + len/2], cut into
  // facets: at each column's s, `column(s)` gives the facet line's centre, its
  // direction across (unit) and the normal.
  struct Column {
    Vector3d centre, across, normal;
  };
  auto rectangle = [&](int i, double s0, double len, double height, int corner,
                       const auto& column) {
    const int na = count(len), nu = count(height);
    const double da = len / na, du = height / nu;
    for (int a = 0; a < na; ++a) {
      const Column c = column(s0 - 0.5 * len + (a + 0.5) * da);
      for (int b = 0; b < nu; ++b) {
        Scatterer sc;
        sc.kind = Scatterer::Kind::kFacet;
        sc.p = c.centre + (-0.5 * height + (b + 0.5) * du) * c.across;
        sc.dir = c.normal;
        sc.size = da * du;
        sc.defect = i;
        sc.corner = corner;
        out.push_back(sc);
      }
      check();
    }
  };
  for (int i = 0; i < static_cast<int>(part.defects.size()); ++i) {
    const WeldDefect& d = part.defects[i];
    std::visit(
        [&](const auto& k) {
          using T = std::decay_t<decltype(k)>;
          if constexpr (std::is_same_v<T, SideDrilledHole>) {
            const int n = count(k.length_mm);
            const double dl = k.length_mm / n;
            for (int j = 0; j < n; ++j) {
              const double s = d.s_mm - 0.5 * k.length_mm + (j + 0.5) * dl;
              Scatterer sc;
              sc.kind = Scatterer::Kind::kCylinder;
              sc.p = g.Point(s, d.y_mm, d.d_mm);
              // The hole follows the weld: its axis is ∂p/∂s.
              const double h = std::min(0.5 * dl, 0.05);
              sc.dir = (g.Point(s + h, d.y_mm, d.d_mm) -
                        g.Point(s - h, d.y_mm, d.d_mm))
                           .normalized();
              sc.radius_mm = 0.5 * k.diameter_mm;
              sc.size = dl;
              sc.defect = i;
              out.push_back(sc);
            }
            check();
          } else if constexpr (std::is_same_v<T, FlatBottomHole>) {
            const WeldFrame f = g.Frame(d.s_mm, d.y_mm);
            const double t = k.tilt_deg * kDeg;
            const Vector3d n =
                (-std::cos(t) * f.normal + std::sin(t) * f.offset_dir)
                    .normalized();
            const Vector3d e1 = f.along;
            const Vector3d e2 = n.cross(e1).normalized();
            const Vector3d c = f.p + d.d_mm * f.normal;
            const double r = 0.5 * k.diameter_mm;
            const int m = count(k.diameter_mm);
            const double h = k.diameter_mm / m;
            for (int a = 0; a < m; ++a) {
              for (int b = 0; b < m; ++b) {
                const double x = -r + (a + 0.5) * h, y = -r + (b + 0.5) * h;
                if (x * x + y * y > r * r) continue;
                Scatterer sc;
                sc.kind = Scatterer::Kind::kFacet;
                sc.p = c + x * e1 + y * e2;
                sc.dir = n;
                sc.size = h * h;
                sc.defect = i;
                out.push_back(sc);
              }
            }
            check();
          } else if constexpr (std::is_same_v<T, Notch>) {
            const double wall = part.wall_mm;
            const double mid =
                k.root ? wall - 0.5 * k.height_mm : 0.5 * k.height_mm;
            rectangle(
                i, d.s_mm, k.length_mm, k.height_mm, k.root ? 1 : 2,
                [&](double s) {
                  const WeldFrame f = g.Frame(s, d.y_mm);
                  return Column{f.p + mid * f.normal, f.normal, f.offset_dir};
                });
          } else if constexpr (std::is_same_v<T, LackOfFusion>) {
            const double b = part.bead.bevel_angle_deg * kDeg;
            const double y = k.side * g.FusionHalfWidth(d.d_mm);
            const double face = k.height_mm / std::cos(b);
            rectangle(i, d.s_mm, k.length_mm, face, 0, [&](double s) {
              const WeldFrame f = g.Frame(s, y);
              // Up the face (d decreasing) the fusion line moves outwards by
              // tan(bevel) per mm; the face's normal points away from the
              // weld and down.
              const Vector3d up =
                  (-f.normal + k.side * std::tan(b) * f.offset_dir)
                      .normalized();
              const Vector3d n =
                  (k.side * std::cos(b) * f.offset_dir + std::sin(b) * f.normal)
                      .normalized();
              return Column{f.p + d.d_mm * f.normal, up, n};
            });
          } else {
            for (const Vector3d& o : PoreOffsets(k)) {
              const WeldFrame f = g.Frame(d.s_mm + o.x(), d.y_mm + o.y());
              Scatterer sc;
              sc.kind = Scatterer::Kind::kSphere;
              sc.p = f.p + (d.d_mm + o.z()) * f.normal;
              sc.radius_mm = 0.5 * k.pore_diameter_mm;
              sc.defect = i;
              out.push_back(sc);
            }
            check();
          }
        },
        d.kind);
  }
  return out;
}

}  // namespace utcell::welds
