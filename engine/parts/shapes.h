#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "engine/parts/surface.h"

namespace utcell::parts {

/// A flat plate. W: origin at a corner of the top face, x along the length, y
/// along the width, z out of the top face (the material is z ∈ [-thickness,
/// 0]). Surfaces: "top" (z = 0, normal +z, u = x, v = y) and "bottom" (z =
/// -thickness, normal -z, u = x, v = y as seen through the plate).
struct PlateShape {
  double length_mm = 0.0;
  double width_mm = 0.0;
  double thickness_mm = 0.0;
};

/// A box open at the top (seed 000 §5.2). W: origin at the outer bottom corner,
/// outer extent [0, L] × [0, W] × [0, H]; the cavity is
/// [t, L-t] × [t, W-t] × [t, H]. Surfaces are the outer faces: "x-" (x = 0),
/// "x+" (x = L) with u = y, v = z; "y-" (y = 0), "y+" (y = W) with u = x, v =
/// z; "bottom" (z = 0, normal -z) with u = x, v = y.
struct SemiEnclosedBoxShape {
  double length_mm = 0.0;
  double width_mm = 0.0;
  double height_mm = 0.0;
  double thickness_mm = 0.0;
};

/// A tube (seed 000 §4.2, §5.3). Axis = W z from 0 to length; the outer surface
/// "outer" has u = z and v = arc length from +x counter-clockwise about +z,
/// v ∈ [0, π·OD) (periodic). open_ends = 2: both ends open; 1: closed at z = 0
/// by a cap of the wall thickness, open at z = length.
struct TubeShape {
  double outer_diameter_mm = 0.0;
  double thickness_mm = 0.0;
  double length_mm = 0.0;
  int open_ends = 2;
};

/// Throw InvalidArgument("shape.<member>", ...) unless every length is finite
/// and positive and the walls fit (box: 2t < L, 2t < W, t < H; tube: 2t < OD;
/// open_ends ∈ {1, 2}).
void ValidateShape(const PlateShape& s);
void ValidateShape(const SemiEnclosedBoxShape& s);
void ValidateShape(const TubeShape& s);

/// The named surfaces of a shape, in the order listed above. Validates first.
std::vector<std::shared_ptr<const Surface>> MakeSurfaces(const PlateShape& s);
std::vector<std::shared_ptr<const Surface>> MakeSurfaces(
    const SemiEnclosedBoxShape& s);
std::vector<std::shared_ptr<const Surface>> MakeSurfaces(const TubeShape& s);

/// The workpieces of seed 000: the PMMA box 520 × 500 × 400 mm with 12 mm walls
/// (§5.2) and the GFRP tube OD 250 mm, wall 25 mm, 1500 mm long (§5.3; one end
/// closed: the part is semi-enclosed).
SemiEnclosedBoxShape PaperBox();
TubeShape PaperTube();

}  // namespace utcell::parts
