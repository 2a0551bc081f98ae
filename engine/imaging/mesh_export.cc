#include "engine/imaging/mesh_export.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <string>

#include "engine/geometry/errors.h"

namespace utcell::imaging {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the PLY and glTF writers copy little-endian memory as is");

void CheckMesh(const ColoredMesh& mesh) {
  const std::size_t n = mesh.positions_W.size();
  if (n == 0 || mesh.triangles.empty()) {
    throw InvalidArgument("mesh", "the mesh has no vertex or no triangle");
  }
  if (mesh.normals_W.size() != n || mesh.colors_rgb.size() != n) {
    throw InvalidArgument("mesh",
                          "positions, normals and colours differ in size");
  }
}

std::string Float(float v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", static_cast<double>(v));
  return buf;
}

}  // namespace

namespace {

ColoredMesh BuildMesh(const Cscan& cscan, const SurfaceMap& map,
                      const CscanRenderOptions& colours, bool close_v,
                      bool flip) {
  const GridSpec& g = cscan.grid;
  ValidateGridSpec(g);
  if (g.width < 2) {
    throw InvalidArgument("width", "a mesh needs a grid at least 2 cells wide");
  }
  if (g.height < (close_v ? 3 : 2)) {
    throw InvalidArgument("height",
                          "a mesh needs a grid at least 2 cells high (3 when "
                          "closed in v)");
  }
  const std::size_t n = static_cast<std::size_t>(g.width) * g.height;
  if (cscan.values.size() != n) {
    throw InvalidArgument(
        "values", "the C-scan holds " + std::to_string(cscan.values.size()) +
                      " values for " + std::to_string(n) + " cells");
  }
  if (!map) throw InvalidArgument("map", "the surface map is empty");
  const auto [lo, hi] = CscanColorRange(cscan, colours);

  ColoredMesh mesh;
  mesh.closed_v = close_v;
  mesh.positions_W.resize(n);
  mesh.normals_W.assign(n, {0.0f, 0.0f, 0.0f});
  mesh.colors_rgb.resize(n);
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      const std::size_t k = static_cast<std::size_t>(r) * g.width + c;
      const Eigen::Vector3d p = map(cscan.u_mm(c), cscan.v_mm(r));
      if (!p.allFinite()) {
        throw InvalidArgument("map",
                              "the surface map gave a non-finite point "
                              "at u = " +
                                  std::to_string(cscan.u_mm(c)) + " mm, v = " +
                                  std::to_string(cscan.v_mm(r)) + " mm");
      }
      mesh.positions_W[k] = {static_cast<float>(p.x()),
                             static_cast<float>(p.y()),
                             static_cast<float>(p.z())};
      const double v = cscan.values[k];
      const cv::Vec3b bgr =
          std::isnan(v) ? kNoDataColor
                        : PaletteColor(colours.palette, (v - lo) / (hi - lo));
      mesh.colors_rgb[k] = {bgr[2], bgr[1], bgr[0]};
    }
  }
  const int quad_rows = close_v ? g.height : g.height - 1;
  mesh.triangles.reserve(static_cast<std::size_t>(quad_rows) * (g.width - 1) *
                         2);
  for (int r = 0; r < quad_rows; ++r) {
    const int r1 = (r + 1) % g.height;
    for (int c = 0; c + 1 < g.width; ++c) {
      const auto a = static_cast<std::uint32_t>(r * g.width + c);
      const auto b = a + 1;                                         // +u
      const auto d = static_cast<std::uint32_t>(r1 * g.width + c);  // +v
      const auto e = d + 1;
      // Counter-clockwise seen from du × dv.
      if (flip) {
        mesh.triangles.push_back({a, e, b});
        mesh.triangles.push_back({a, d, e});
      } else {
        mesh.triangles.push_back({a, b, e});
        mesh.triangles.push_back({a, e, d});
      }
    }
  }
  // Area-weighted vertex normals (the cross product's length is twice the
  // area), accumulated in double and normalised once.
  std::vector<Eigen::Vector3d> acc(n, Eigen::Vector3d::Zero());
  auto point = [&](std::uint32_t i) {
    const auto& q = mesh.positions_W[i];
    return Eigen::Vector3d(q[0], q[1], q[2]);
  };
  for (const auto& t : mesh.triangles) {
    const Eigen::Vector3d p0 = point(t[0]);
    const Eigen::Vector3d nrm = (point(t[1]) - p0).cross(point(t[2]) - p0);
    for (std::uint32_t i : t) acc[i] += nrm;
  }
  for (std::size_t i = 0; i < n; ++i) {
    const double len = acc[i].norm();
    if (len > 0.0) {
      const Eigen::Vector3d u = acc[i] / len;
      mesh.normals_W[i] = {static_cast<float>(u.x()), static_cast<float>(u.y()),
                           static_cast<float>(u.z())};
    }
  }
  return mesh;
}

}  // namespace

ColoredMesh BuildCscanMesh(const Cscan& cscan, const SurfaceMap& map,
                           const CscanRenderOptions& colours, bool close_v) {
  return BuildMesh(cscan, map, colours, close_v, false);
}

ColoredMesh BuildCscanMesh(const Cscan& cscan, const parts::Surface& surface,
                           const CscanRenderOptions& colours) {
  const parts::UvBounds b = surface.bounds();
  const GridSpec& g = cscan.grid;
  ValidateGridSpec(g);
  const double tol_u = 0.5 * g.pitch_u_mm + 1e-9;
  const double tol_v = 0.5 * g.pitch_v_mm + 1e-9;
  const SurfaceMap map = [&](double u, double v) {
    if (u < b.u_min_mm && u > b.u_min_mm - tol_u) u = b.u_min_mm;
    if (u > b.u_max_mm && u < b.u_max_mm + tol_u) u = b.u_max_mm;
    if (!b.v_periodic) {
      if (v < b.v_min_mm && v > b.v_min_mm - tol_v) v = b.v_min_mm;
      if (v > b.v_max_mm && v < b.v_max_mm + tol_v) v = b.v_max_mm;
    }
    return surface.Evaluate(u, v).p_W;
  };
  bool close = false;
  if (b.v_periodic) {
    const double period = b.v_max_mm - b.v_min_mm;
    close = std::abs(g.height * g.pitch_v_mm - period) <= 1e-6 * period;
  }
  // Wind the triangles so their normals agree with the surface's outward
  // normal (the tube's chart has du × dv pointing inward), judged at the
  // grid's centre cell.
  const double uc = cscan.u_mm(g.width / 2), vc = cscan.v_mm(g.height / 2);
  const parts::SurfacePoint sp = surface.Evaluate(
      std::clamp(uc, b.u_min_mm, b.u_max_mm),
      b.v_periodic ? vc : std::clamp(vc, b.v_min_mm, b.v_max_mm));
  const bool flip = sp.du_W.cross(sp.dv_W).dot(sp.n_W) < 0.0;
  return BuildMesh(cscan, map, colours, close, flip);
}

namespace {

// Collects bytes into pieces of about `piece_bytes` for the sink.
class PieceWriter {
 public:
  PieceWriter(const ByteSink& sink, std::size_t piece_bytes)
      : sink_(sink), piece_bytes_(std::max<std::size_t>(piece_bytes, 1)) {
    buffer_.reserve(piece_bytes_ + 32);
  }
  template <typename T>
  void Raw(const T& value) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(&value);
    buffer_.insert(buffer_.end(), p, p + sizeof(T));
    if (buffer_.size() >= piece_bytes_) Flush();
  }
  // Split at the piece size, so that a long header makes no long piece.
  void Bytes(std::span<const std::uint8_t> bytes) {
    while (!bytes.empty()) {
      const std::size_t room =
          piece_bytes_ > buffer_.size() ? piece_bytes_ - buffer_.size() : 1;
      const std::size_t take = std::min(room, bytes.size());
      buffer_.insert(buffer_.end(), bytes.begin(), bytes.begin() + take);
      bytes = bytes.subspan(take);
      if (buffer_.size() >= piece_bytes_) Flush();
    }
  }
  void Text(const std::string& s) {
    Bytes(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()));
  }
  void Flush() {
    if (buffer_.empty()) return;
    written_ += buffer_.size();
    sink_(buffer_);
    buffer_.clear();
  }
  std::size_t written() const { return written_ + buffer_.size(); }

 private:
  const ByteSink& sink_;
  std::size_t piece_bytes_;
  std::vector<std::uint8_t> buffer_;
  std::size_t written_ = 0;
};

std::string PlyHeader(const ColoredMesh& mesh) {
  CheckMesh(mesh);
  return "ply\nformat binary_little_endian 1.0\n"
         "comment utcell C-scan on the scanned surface\n"
         "comment units mm, frame W (part)\n"
         "element vertex " +
         std::to_string(mesh.positions_W.size()) +
         "\nproperty float x\nproperty float y\nproperty float z\n"
         "property float nx\nproperty float ny\nproperty float nz\n"
         "property uchar red\nproperty uchar green\nproperty uchar blue\n"
         "element face " +
         std::to_string(mesh.triangles.size()) +
         "\nproperty list uchar int vertex_indices\nend_header\n";
}

// What a .glb of the mesh holds besides the mesh's arrays: its JSON chunk
// (padded to 4 bytes) and the sizes.
struct GlbLayout {
  std::string json;
  std::size_t bin_bytes = 0;
  std::size_t bin_padded = 0;
  std::size_t total = 0;
};

GlbLayout GlbLayoutOf(const ColoredMesh& mesh) {
  CheckMesh(mesh);
  const std::size_t n = mesh.positions_W.size();
  const std::size_t m = mesh.triangles.size();
  if (n > std::numeric_limits<std::uint32_t>::max() / 12 ||
      m > std::numeric_limits<std::uint32_t>::max() / 16) {
    throw InvalidArgument("mesh", "the mesh is too large for one glTF buffer");
  }
  // BIN layout: positions, normals, colours (RGBA, 4 bytes each, so every
  // view starts 4-byte aligned), indices.
  const std::size_t pos_bytes = 12 * n, nrm_bytes = 12 * n, col_bytes = 4 * n;
  const std::size_t idx_bytes = 12 * m;
  GlbLayout out;
  out.bin_bytes = pos_bytes + nrm_bytes + col_bytes + idx_bytes;

  std::array<float, 3> mn{}, mx{};
  for (int a = 0; a < 3; ++a) {
    mn[a] = std::numeric_limits<float>::infinity();
    mx[a] = -mn[a];
  }
  for (const auto& p : mesh.positions_W) {
    for (int a = 0; a < 3; ++a) {
      mn[a] = std::min(mn[a], p[a]);
      mx[a] = std::max(mx[a], p[a]);
    }
  }
  const std::string N = std::to_string(n);
  std::string& json = out.json;
  json.reserve(2048);
  json += "{\"asset\":{\"version\":\"2.0\",\"generator\":\"utcell\"},";
  json += "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],";
  json +=
      "\"nodes\":[{\"name\":\"cscan\",\"mesh\":0,\"matrix\":[0.001,0,0,0,0,0,"
      "-0.001,0,0,0.001,0,0,0,0,0,1]}],";
  json +=
      "\"meshes\":[{\"name\":\"cscan\",\"primitives\":[{\"attributes\":{"
      "\"POSITION\":0,\"NORMAL\":1,\"COLOR_0\":2},\"indices\":3,\"material\":0,"
      "\"mode\":4}]}],";
  json +=
      "\"materials\":[{\"name\":\"vertex colours\",\"doubleSided\":true,"
      "\"pbrMetallicRoughness\":{\"baseColorFactor\":[1,1,1,1],"
      "\"metallicFactor\":0,\"roughnessFactor\":1}}],";
  json +=
      "\"buffers\":[{\"byteLength\":" + std::to_string(out.bin_bytes) + "}],";
  std::size_t offset = 0;
  auto view = [&](std::size_t bytes, int target) {
    std::string s = "{\"buffer\":0,\"byteOffset\":" + std::to_string(offset) +
                    ",\"byteLength\":" + std::to_string(bytes) +
                    ",\"target\":" + std::to_string(target) + "}";
    offset += bytes;
    return s;
  };
  // One statement each: the operands of + are evaluated in no fixed order,
  // and view() advances the offset.
  const std::string v_pos = view(pos_bytes, 34962);
  const std::string v_nrm = view(nrm_bytes, 34962);
  const std::string v_col = view(col_bytes, 34962);
  const std::string v_idx = view(idx_bytes, 34963);
  json += "\"bufferViews\":[" + v_pos + "," + v_nrm + "," + v_col + "," +
          v_idx + "],";
  json += "\"accessors\":[";
  json += "{\"bufferView\":0,\"componentType\":5126,\"count\":" + N +
          ",\"type\":\"VEC3\",\"min\":[" + Float(mn[0]) + "," + Float(mn[1]) +
          "," + Float(mn[2]) + "],\"max\":[" + Float(mx[0]) + "," +
          Float(mx[1]) + "," + Float(mx[2]) + "]},";
  json += "{\"bufferView\":1,\"componentType\":5126,\"count\":" + N +
          ",\"type\":\"VEC3\"},";
  json +=
      "{\"bufferView\":2,\"componentType\":5121,\"normalized\":true,"
      "\"count\":" +
      N + ",\"type\":\"VEC4\"},";
  json += "{\"bufferView\":3,\"componentType\":5125,\"count\":" +
          std::to_string(3 * m) + ",\"type\":\"SCALAR\"}]}";
  while (json.size() % 4 != 0) json += ' ';

  out.bin_padded = (out.bin_bytes + 3) / 4 * 4;
  out.total = 12 + 8 + json.size() + 8 + out.bin_padded;
  if (out.total > std::numeric_limits<std::uint32_t>::max()) {
    throw InvalidArgument("mesh", "the mesh is too large for a .glb file");
  }
  return out;
}

std::vector<std::uint8_t> Collect(
    std::size_t size, const std::function<void(const ByteSink& sink)>& write) {
  std::vector<std::uint8_t> out;
  out.reserve(size);
  write([&](std::span<const std::uint8_t> piece) {
    out.insert(out.end(), piece.begin(), piece.end());
  });
  return out;
}

}  // namespace

std::size_t PlySize(const ColoredMesh& mesh) {
  return PlyHeader(mesh).size() + mesh.positions_W.size() * 27 +
         mesh.triangles.size() * 13;
}

void WritePly(const ColoredMesh& mesh, const ByteSink& sink,
              std::size_t piece_bytes) {
  const std::string header = PlyHeader(mesh);
  PieceWriter out(sink, piece_bytes);
  out.Text(header);
  for (std::size_t i = 0; i < mesh.positions_W.size(); ++i) {
    for (float f : mesh.positions_W[i]) out.Raw(f);
    for (float f : mesh.normals_W[i]) out.Raw(f);
    out.Bytes(mesh.colors_rgb[i]);
  }
  for (const auto& t : mesh.triangles) {
    out.Raw(std::uint8_t{3});
    for (std::uint32_t i : t) out.Raw(static_cast<std::int32_t>(i));
  }
  out.Flush();
}

std::vector<std::uint8_t> EncodePly(const ColoredMesh& mesh) {
  return Collect(PlySize(mesh),
                 [&](const ByteSink& sink) { WritePly(mesh, sink); });
}

std::size_t GlbSize(const ColoredMesh& mesh) { return GlbLayoutOf(mesh).total; }

void WriteGlb(const ColoredMesh& mesh, const ByteSink& sink,
              std::size_t piece_bytes) {
  const GlbLayout layout = GlbLayoutOf(mesh);
  PieceWriter out(sink, piece_bytes);
  out.Raw(std::uint32_t{0x46546C67});  // "glTF"
  out.Raw(std::uint32_t{2});
  out.Raw(static_cast<std::uint32_t>(layout.total));
  out.Raw(static_cast<std::uint32_t>(layout.json.size()));
  out.Raw(std::uint32_t{0x4E4F534A});  // "JSON"
  out.Text(layout.json);
  out.Raw(static_cast<std::uint32_t>(layout.bin_padded));
  out.Raw(std::uint32_t{0x004E4942});  // "BIN\0"
  for (const auto& p : mesh.positions_W) {
    for (float f : p) out.Raw(f);
  }
  for (const auto& p : mesh.normals_W) {
    for (float f : p) out.Raw(f);
  }
  for (const auto& c : mesh.colors_rgb) {
    out.Bytes(c);
    out.Raw(std::uint8_t{255});
  }
  for (const auto& t : mesh.triangles) {
    for (std::uint32_t i : t) out.Raw(i);
  }
  for (std::size_t k = layout.bin_bytes; k < layout.bin_padded; ++k)
    out.Raw(std::uint8_t{0});
  out.Flush();
}

std::vector<std::uint8_t> EncodeGlb(const ColoredMesh& mesh) {
  return Collect(GlbSize(mesh),
                 [&](const ByteSink& sink) { WriteGlb(mesh, sink); });
}

}  // namespace utcell::imaging
