#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "engine/parts/defects.h"
#include "engine/parts/mesh.h"
#include "engine/parts/shapes.h"
#include "engine/parts/surface.h"
#include "engine/ultrasound/materials.h"

namespace utcell::parts {

/// A part imported from a mesh (STL): the scanned surface and its wall
/// thickness.
struct MeshShape {
  std::shared_ptr<const TriangleMesh> mesh;
  double thickness_mm = 0.0;
};

using Shape =
    std::variant<PlateShape, SemiEnclosedBoxShape, TubeShape, MeshShape>;

/// "plate", "semi_enclosed_box", "tube", "mesh".
const char* ShapeTypeName(const Shape& shape);

/// A defect of a part located in W: what an acquisition needs to project it
/// into a beam plane.
struct DefectLocation {
  const Defect* defect = nullptr;
  const Surface* surface = nullptr;
  Eigen::Vector2d center_uv_mm = Eigen::Vector2d::Zero();  // bounding circle
  double radius_mm = 0.0;
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();   // on the surface
  Eigen::Vector3d normal_W = Eigen::Vector3d::UnitZ();  // outward at the center
  double distance_mm =
      0.0;  // query to the defect's bounding circle (0 = inside)
};

/// A part: shape, material, defects and its named surfaces. Immutable after
/// MakePart and cheap to copy (surfaces are shared).
class Part {
 public:
  const std::string& name() const { return name_; }
  const Shape& shape() const { return shape_; }
  const ultrasound::Material& material() const { return material_; }
  const std::vector<Defect>& defects() const { return defects_; }
  const std::vector<std::shared_ptr<const Surface>>& surfaces() const {
    return surfaces_;
  }
  /// nullptr when the part has no surface of that name.
  const Surface* FindSurface(const std::string& name) const;
  /// Throws InvalidArgument(field, ...) naming the surfaces that exist.
  const Surface& GetSurface(const std::string& name,
                            const std::string& field = "surface") const;
  std::vector<std::string> SurfaceNames() const;

  /// Defects of `surface` whose outline contains (u, v) or lies within
  /// `margin_mm` of it (bounding-circle test), e.g. the beam radius.
  std::vector<DefectLocation> DefectsNearUv(const std::string& surface,
                                            double u_mm, double v_mm,
                                            double margin_mm) const;
  /// Defects of any surface whose bounding circle (placed at its depth, in W)
  /// comes within `margin_mm` of the line o_W + s·dir_W (a beam axis).
  std::vector<DefectLocation> DefectsNearLine(const Eigen::Vector3d& o_W,
                                              const Eigen::Vector3d& dir_W,
                                              double margin_mm) const;

 private:
  friend Part MakePart(std::string, Shape, ultrasound::Material,
                       std::vector<Defect>);
  std::string name_;
  Shape shape_;
  ultrasound::Material material_;
  std::vector<Defect> defects_;
  std::vector<std::shared_ptr<const Surface>> surfaces_;
  std::vector<DefectLocation> located_;  // one per defect (defect unset)
};

/// Builds and validates a part. Throws InvalidArgument with fields
/// "shape.<member>", "material.<member>" (ValidateMaterial),
/// "defects[i].surface" (unknown surface), "defects[i].<member>"
/// (ValidateDefect), "name" (empty).
Part MakePart(std::string name, Shape shape, ultrasound::Material material,
              std::vector<Defect> defects);

}  // namespace utcell::parts
