#include "engine/parts/shapes.h"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <string>
#include <string_view>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::parts {
namespace {

using Eigen::Vector3d;

// A rectangle p = origin + u·e_u + v·e_v with constant outward normal; u and v
// are arc length, so rasters need no integration.
class PlanarSurface : public Surface {
 public:
  PlanarSurface(std::string name, Vector3d origin, Vector3d e_u, Vector3d e_v,
                Vector3d n, UvBounds bounds, double thickness_mm)
      : name_(std::move(name)),
        origin_(origin),
        e_u_(e_u),
        e_v_(e_v),
        n_(n),
        bounds_(bounds),
        thickness_mm_(thickness_mm) {}

  const std::string& name() const override { return name_; }
  UvBounds bounds() const override { return bounds_; }
  double wall_thickness_mm() const override { return thickness_mm_; }

  SurfacePoint Evaluate(double u, double v) const override {
    CheckInBounds(bounds_, u, v);
    return SurfacePoint{origin_ + u * e_u_ + v * e_v_, n_, e_u_, e_v_};
  }

  SurfaceProjection Project(const Vector3d& p_W) const override {
    const Vector3d d = p_W - origin_;
    const double u =
        std::clamp(d.dot(e_u_), bounds_.u_min_mm, bounds_.u_max_mm);
    const double v =
        std::clamp(d.dot(e_v_), bounds_.v_min_mm, bounds_.v_max_mm);
    const Vector3d p = origin_ + u * e_u_ + v * e_v_;
    return SurfaceProjection{u, v, (p_W - p).norm(), p};
  }

  WallCrossing CrossWall(double u, double v) const override {
    const SurfacePoint sp = Evaluate(u, v);
    const double t = PathInMaterial(sp.p_W);
    return WallCrossing{sp.p_W, sp.p_W - t * n_, t};
  }

  double LineLength(ScanAxis, double, double from, double to) const override {
    return IsometricLineLength(from, to);
  }
  void SampleLine(ScanAxis axis, double fixed, double from, double to,
                  bool closed, std::span<LineSample> out) const override {
    IsometricSampleLine(axis, fixed, from, to, closed, out);
  }

 protected:
  // Length of material along -n from the entry point p (a plain slab by
  // default).
  virtual double PathInMaterial(const Vector3d&) const { return thickness_mm_; }
  const Vector3d& normal() const { return n_; }

 private:
  std::string name_;
  Vector3d origin_, e_u_, e_v_, n_;
  UvBounds bounds_;
  double thickness_mm_;
};

// A box wall: the beam along -n leaves the material into the cavity after one
// wall thickness, unless it enters where another wall or the floor lies behind
// (near an edge or below the cavity floor): then it stays in material across
// the box.
class BoxWallSurface : public PlanarSurface {
 public:
  BoxWallSurface(std::string name, Vector3d origin, Vector3d e_u, Vector3d e_v,
                 Vector3d n, UvBounds bounds, const SemiEnclosedBoxShape& box)
      : PlanarSurface(std::move(name), origin, e_u, e_v, n, bounds,
                      box.thickness_mm),
        box_(box) {}

 protected:
  double PathInMaterial(const Vector3d& p) const override {
    const double t = box_.thickness_mm;
    const Vector3d extent(box_.length_mm, box_.width_mm, box_.height_mm);
    int axis = 0;
    normal().cwiseAbs().maxCoeff(&axis);
    bool in_cavity_section = true;
    for (int i = 0; i < 3; ++i) {
      if (i == axis) continue;
      const double hi = i == 2 ? extent[2] : extent[i] - t;  // open top
      in_cavity_section = in_cavity_section && p[i] > t && p[i] < hi;
    }
    return in_cavity_section ? t : extent[axis];
  }

 private:
  SemiEnclosedBoxShape box_;
};

class TubeOuterSurface : public Surface {
 public:
  explicit TubeOuterSurface(const TubeShape& tube)
      : tube_(tube), radius_mm_(0.5 * tube.outer_diameter_mm) {
    bounds_ = UvBounds{0.0, tube.length_mm, 0.0,
                       std::numbers::pi * tube.outer_diameter_mm, true};
  }

  const std::string& name() const override { return name_; }
  UvBounds bounds() const override { return bounds_; }
  double wall_thickness_mm() const override { return tube_.thickness_mm; }

  SurfacePoint Evaluate(double u, double v) const override {
    CheckInBounds(bounds_, u, v);
    const double theta = WrapV(bounds_, v) / radius_mm_;
    const double c = std::cos(theta), s = std::sin(theta);
    return SurfacePoint{Vector3d(radius_mm_ * c, radius_mm_ * s, u),
                        Vector3d(c, s, 0.0), Vector3d::UnitZ(),
                        Vector3d(-s, c, 0.0)};
  }

  SurfaceProjection Project(const Vector3d& p_W) const override {
    double theta = std::atan2(p_W.y(), p_W.x());  // 0 on the axis itself
    if (theta < 0) theta += 2.0 * std::numbers::pi;
    const double v = WrapV(bounds_, theta * radius_mm_);
    const double u = std::clamp(p_W.z(), 0.0, tube_.length_mm);
    const Vector3d p = Evaluate(u, v).p_W;
    return SurfaceProjection{u, v, (p_W - p).norm(), p};
  }

  WallCrossing CrossWall(double u, double v) const override {
    const SurfacePoint sp = Evaluate(u, v);
    // Over the end cap the beam stays in the material across the diameter.
    const double t = (tube_.open_ends == 1 && u < tube_.thickness_mm)
                         ? tube_.outer_diameter_mm
                         : tube_.thickness_mm;
    return WallCrossing{sp.p_W, sp.p_W - t * sp.n_W, t};
  }

  double LineLength(ScanAxis, double, double from, double to) const override {
    return IsometricLineLength(from, to);
  }
  void SampleLine(ScanAxis axis, double fixed, double from, double to,
                  bool closed, std::span<LineSample> out) const override {
    IsometricSampleLine(axis, fixed, from, to, closed, out);
  }

 private:
  std::string name_ = "outer";
  TubeShape tube_;
  double radius_mm_;
  UvBounds bounds_;
};

}  // namespace

namespace {

// A dimension of the part: finite and > 0 mm, named "shape.NAME".
void RequireLength(double value, std::string_view name) {
  RequirePositive(value, "shape." + std::string(name),
                  " must be a finite length > 0 mm", name);
}

}  // namespace

void ValidateShape(const PlateShape& s) {
  RequireLength(s.length_mm, "length_mm");
  RequireLength(s.width_mm, "width_mm");
  RequireLength(s.thickness_mm, "thickness_mm");
}

void ValidateShape(const SemiEnclosedBoxShape& s) {
  RequireLength(s.length_mm, "length_mm");
  RequireLength(s.width_mm, "width_mm");
  RequireLength(s.height_mm, "height_mm");
  RequireLength(s.thickness_mm, "thickness_mm");
  if (2.0 * s.thickness_mm >= std::min(s.length_mm, s.width_mm) ||
      s.thickness_mm >= s.height_mm) {
    throw InvalidArgument(
        "shape.thickness_mm",
        "thickness_mm = " + FormatNumber(s.thickness_mm) +
            " leaves no cavity: it must be below half the length and width and "
            "below the height");
  }
}

void ValidateShape(const TubeShape& s) {
  RequireLength(s.outer_diameter_mm, "outer_diameter_mm");
  RequireLength(s.thickness_mm, "thickness_mm");
  RequireLength(s.length_mm, "length_mm");
  if (2.0 * s.thickness_mm >= s.outer_diameter_mm) {
    throw InvalidArgument("shape.thickness_mm",
                          "thickness_mm = " + FormatNumber(s.thickness_mm) +
                              " must be below half the outer diameter");
  }
  if (s.open_ends != 1 && s.open_ends != 2) {
    throw InvalidArgument("shape.open_ends",
                          "open_ends = " + std::to_string(s.open_ends) +
                              " must be 1 (one end closed) or 2");
  }
}

std::vector<std::shared_ptr<const Surface>> MakeSurfaces(const PlateShape& s) {
  ValidateShape(s);
  const UvBounds b{0.0, s.length_mm, 0.0, s.width_mm, false};
  return {std::make_shared<PlanarSurface>("top", Vector3d::Zero(),
                                          Vector3d::UnitX(), Vector3d::UnitY(),
                                          Vector3d::UnitZ(), b, s.thickness_mm),
          std::make_shared<PlanarSurface>(
              "bottom", Vector3d(0, 0, -s.thickness_mm), Vector3d::UnitX(),
              Vector3d::UnitY(), -Vector3d::UnitZ(), b, s.thickness_mm)};
}

std::vector<std::shared_ptr<const Surface>> MakeSurfaces(
    const SemiEnclosedBoxShape& s) {
  ValidateShape(s);
  const double L = s.length_mm, W = s.width_mm, H = s.height_mm;
  const Vector3d ex = Vector3d::UnitX(), ey = Vector3d::UnitY(),
                 ez = Vector3d::UnitZ();
  const UvBounds side_x{0.0, W, 0.0, H, false};
  const UvBounds side_y{0.0, L, 0.0, H, false};
  return {
      std::make_shared<BoxWallSurface>("x-", Vector3d::Zero(), ey, ez, -ex,
                                       side_x, s),
      std::make_shared<BoxWallSurface>("x+", Vector3d(L, 0, 0), ey, ez, ex,
                                       side_x, s),
      std::make_shared<BoxWallSurface>("y-", Vector3d::Zero(), ex, ez, -ey,
                                       side_y, s),
      std::make_shared<BoxWallSurface>("y+", Vector3d(0, W, 0), ex, ez, ey,
                                       side_y, s),
      std::make_shared<BoxWallSurface>("bottom", Vector3d::Zero(), ex, ey, -ez,
                                       UvBounds{0.0, L, 0.0, W, false}, s)};
}

std::vector<std::shared_ptr<const Surface>> MakeSurfaces(const TubeShape& s) {
  ValidateShape(s);
  return {std::make_shared<TubeOuterSurface>(s)};
}

SemiEnclosedBoxShape PaperBox() { return {520.0, 500.0, 400.0, 12.0}; }
TubeShape PaperTube() { return {250.0, 25.0, 1500.0, 1}; }

}  // namespace utcell::parts
