#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "engine/imaging/cscan.h"
#include "engine/parts/surface.h"

namespace utcell::imaging {

/// A triangle mesh of the scanned surface with one colour per vertex, in the
/// part frame W (mm). One vertex per C-scan cell, at the cell centre's (u, v);
/// two triangles per 2 × 2 block of neighbouring cells, wound
/// counter-clockwise about du × dv (SurfaceMap) or about the surface's
/// outward normal (parts::Surface).
struct ColoredMesh {
  std::vector<std::array<float, 3>> positions_W;  ///< mm
  std::vector<std::array<float, 3>> normals_W;    ///< unit, area-weighted
  std::vector<std::array<std::uint8_t, 3>> colors_rgb;
  std::vector<std::array<std::uint32_t, 3>> triangles;
  /// Whether the last row of cells was joined to the first (closed in v).
  bool closed_v = false;
};

/// (u, v) in mm ↦ point of W in mm.
using SurfaceMap = std::function<Eigen::Vector3d(double u_mm, double v_mm)>;

/// The mesh of `cscan` over the surface `map`, coloured with the palette and
/// colour range of `colours` (the same as RenderCscan: see CscanColorRange);
/// cells without data get kNoDataColor. With `close_v` the last row is joined
/// to the first (a grid that spans one full period of a closed surface).
/// Throws InvalidArgument("width"/"height") for a grid of fewer than 2 × 2
/// cells (or 2 × 3 when close_v), ("values") when values do not match the
/// grid, ("map") for an empty map or a non-finite point, and as
/// CscanColorRange.
ColoredMesh BuildCscanMesh(const Cscan& cscan, const SurfaceMap& map,
                           const CscanRenderOptions& colours = {},
                           bool close_v = false);

/// The same on a parts::Surface (its Evaluate(u, v).p_W). Cell centres up to
/// half a pitch outside the surface's bounds (a grid derived from jittered
/// positions) are clamped onto them; farther ones throw the surface's
/// InvalidArgument("u_mm"/"v_mm"). The mesh is closed in v when the surface
/// is periodic in v and the grid spans exactly one period (as DeriveGridSpec
/// makes it).
ColoredMesh BuildCscanMesh(const Cscan& cscan, const parts::Surface& surface,
                           const CscanRenderOptions& colours = {});

/// Binary little-endian PLY 1.0: vertex (float x y z, float nx ny nz, uchar
/// red green blue), face (list uchar int vertex_indices); comments give the
/// unit (mm) and frame (W).
std::vector<std::uint8_t> EncodePly(const ColoredMesh& mesh);

/// glTF 2.0 binary (.glb): 12-byte header, a JSON chunk (asset, scene,
/// scenes, nodes, meshes, materials, buffers, bufferViews, accessors; POSITION
/// with min/max) and a BIN chunk, both padded to 4 bytes (JSON with spaces,
/// BIN with zeros). Attributes POSITION and NORMAL (float, mm in W), COLOR_0
/// (normalised unsigned byte RGBA); indices unsigned int. The accessors hold W
/// in mm unchanged; the node's matrix turns them into glTF's metres and +Y up
/// (scale 0.001, W's +Z → glTF +Y). Throws InvalidArgument("mesh") for an
/// empty mesh or attribute arrays of unequal size.
std::vector<std::uint8_t> EncodeGlb(const ColoredMesh& mesh);

/// Receives an encoding's bytes piece by piece, in order.
using ByteSink = std::function<void(std::span<const std::uint8_t> piece)>;
/// EncodePly / EncodeGlb without the encoding ever whole in memory: its size
/// (bytes), and its bytes handed to `sink` in pieces of `piece_bytes` to
/// piece_bytes + 8 bytes (the last may be shorter), for a store that takes a
/// blob in pieces. Throw as EncodePly / EncodeGlb; what the sink throws
/// passes through.
std::size_t PlySize(const ColoredMesh& mesh);
void WritePly(const ColoredMesh& mesh, const ByteSink& sink,
              std::size_t piece_bytes = std::size_t{1} << 20);
std::size_t GlbSize(const ColoredMesh& mesh);
void WriteGlb(const ColoredMesh& mesh, const ByteSink& sink,
              std::size_t piece_bytes = std::size_t{1} << 20);

}  // namespace utcell::imaging
