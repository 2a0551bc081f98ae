// libFuzzer target: the STL reader (engine/parts/mesh.h) and the mesh part an
// upload becomes (api::DecodeMeshPart: the chart, the BVH, the surface).
// Oracle: ParseStl throws only utcell::InvalidArgument; a parsed mesh has only
// finite vertices and in-range triangle indices; DecodeMeshPart throws only
// api::ApiError with a 4xx. Anything else escaping is a finding.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "api/part_json.h"
#include "api/problem.h"
#include "engine/core/errors.h"
#include "engine/parts/mesh.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::string_view stl(reinterpret_cast<const char*>(data), size);
  try {
    utcell::parts::TriangleMesh mesh = utcell::parts::ParseStl(stl);
    const auto n = static_cast<std::int64_t>(mesh.vertices.size());
    for (const auto& v : mesh.vertices) {
      if (!v.allFinite()) {
        std::fprintf(stderr, "ParseStl returned a non-finite vertex\n");
        std::abort();
      }
    }
    for (const auto& t : mesh.triangles) {
      for (auto i : t) {
        if (i < 0 || i >= n) {
          std::fprintf(stderr, "ParseStl returned an index out of range\n");
          std::abort();
        }
      }
    }
  } catch (const utcell::InvalidArgument&) {
  }
  try {
    utcell::api::DecodeMeshPart(stl, std::string("fuzz"), std::string("5"),
                                std::string("pmma"));
  } catch (const utcell::api::ApiError& e) {
    if (e.status() < 400 || e.status() >= 500) {
      std::fprintf(stderr, "DecodeMeshPart: status %d: %s\n", e.status(),
                   e.detail().c_str());
      std::abort();
    }
  }
  return 0;
}
