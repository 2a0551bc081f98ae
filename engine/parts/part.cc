#include "engine/parts/part.h"

#include <cmath>
#include <string>
#include <type_traits>

#include "engine/core/errors.h"

namespace utcell::parts {
namespace {

DefectLocation Locate(const Defect& d, const Surface& s) {
  DefectLocation loc;  // .defect is set per query: a copied Part moves it
  loc.surface = &s;
  BoundingCircle(d, loc.center_uv_mm, loc.radius_mm);
  // A polygon's bounding-circle center may fall off a mesh chart; its first
  // vertex lies on the surface by validation.
  try {
    const SurfacePoint sp =
        s.Evaluate(loc.center_uv_mm.x(), loc.center_uv_mm.y());
    loc.center_W = sp.p_W;
    loc.normal_W = sp.n_W;
  } catch (const InvalidArgument&) {
    const Eigen::Vector2d& p = d.vertices_mm.at(0);
    const SurfacePoint sp = s.Evaluate(p.x(), p.y());
    loc.center_W = sp.p_W;
    loc.normal_W = sp.n_W;
    loc.radius_mm *= 2.0;  // still covers the outline from the vertex
  }
  return loc;
}

}  // namespace

const char* ShapeTypeName(const Shape& shape) {
  static constexpr const char* kNames[] = {"plate", "semi_enclosed_box", "tube",
                                           "mesh"};
  return kNames[shape.index()];
}

const Surface* Part::FindSurface(const std::string& name) const {
  for (const auto& s : surfaces_) {
    if (s->name() == name) return s.get();
  }
  return nullptr;
}

const Surface& Part::GetSurface(const std::string& name,
                                const std::string& field) const {
  if (const Surface* s = FindSurface(name)) return *s;
  std::string names;
  for (const auto& s : surfaces_)
    names += (names.empty() ? "" : ", ") + s->name();
  throw InvalidArgument(field, "part '" + name_ + "' has no surface '" + name +
                                   "'; its surfaces are: " + names);
}

std::vector<std::string> Part::SurfaceNames() const {
  std::vector<std::string> names;
  for (const auto& s : surfaces_) names.push_back(s->name());
  return names;
}

std::vector<DefectLocation> Part::DefectsNearUv(const std::string& surface,
                                                double u, double v,
                                                double margin_mm) const {
  std::vector<DefectLocation> out;
  for (std::size_t i = 0; i < located_.size(); ++i) {
    const DefectLocation& loc = located_[i];
    if (loc.surface->name() != surface) continue;
    const UvBounds b = loc.surface->bounds();
    double dv = v - loc.center_uv_mm.y();
    if (b.v_periodic) {
      const double period = b.v_max_mm - b.v_min_mm;
      dv -= period * std::round(dv / period);
    }
    const double dist =
        std::hypot(u - loc.center_uv_mm.x(), dv) - loc.radius_mm;
    if (ContainsUv(defects_[i], b, u, v) || dist <= margin_mm) {
      DefectLocation hit = loc;
      hit.defect = &defects_[i];
      hit.distance_mm = std::max(dist, 0.0);
      out.push_back(hit);
    }
  }
  return out;
}

std::vector<DefectLocation> Part::DefectsNearLine(const Eigen::Vector3d& o,
                                                  const Eigen::Vector3d& dir,
                                                  double margin_mm) const {
  const Eigen::Vector3d d = dir.normalized();
  std::vector<DefectLocation> out;
  for (std::size_t i = 0; i < located_.size(); ++i) {
    const DefectLocation& loc = located_[i];
    const Eigen::Vector3d c =
        loc.center_W - defects_[i].depth_mm * loc.normal_W;
    const Eigen::Vector3d r = c - o;
    const double dist = (r - r.dot(d) * d).norm() - loc.radius_mm;
    if (dist <= margin_mm) {
      DefectLocation hit = loc;
      hit.defect = &defects_[i];
      hit.distance_mm = std::max(dist, 0.0);
      out.push_back(hit);
    }
  }
  return out;
}

Part MakePart(std::string name, Shape shape, ultrasound::Material material,
              std::vector<Defect> defects) {
  if (name.empty()) throw InvalidArgument("name", "a part needs a name");
  try {
    ultrasound::ValidateMaterial(material);
  } catch (const InvalidArgument& e) {
    throw InvalidArgument("material." + e.field(), e.what());
  }
  Part part;
  part.name_ = std::move(name);
  part.material_ = std::move(material);
  part.surfaces_ = std::visit(
      [](const auto& s) -> std::vector<std::shared_ptr<const Surface>> {
        using T = std::decay_t<decltype(s)>;
        if constexpr (std::is_same_v<T, MeshShape>) {
          if (!s.mesh)
            throw InvalidArgument("shape.mesh", "the mesh is missing");
          return {std::make_shared<MeshSurface>(*s.mesh, s.thickness_mm)};
        } else {
          return MakeSurfaces(s);
        }
      },
      shape);
  part.shape_ = std::move(shape);
  for (std::size_t i = 0; i < defects.size(); ++i) {
    const std::string prefix = "defects[" + std::to_string(i) + "]";
    const Surface& s = part.GetSurface(defects[i].surface, prefix + ".surface");
    ValidateDefect(defects[i], s, prefix);
  }
  part.defects_ = std::move(defects);
  for (const Defect& d : part.defects_) {
    part.located_.push_back(Locate(d, *part.FindSurface(d.surface)));
  }
  return part;
}

}  // namespace utcell::parts
