// libFuzzer target: the CAM trajectory CSV reader
// (engine/planning/cam_import.h). Oracle: it throws only
// utcell::InvalidArgument; every point it returns is finite, within
// kMaxCamCoordinateMm, with a unit normal, and there are at most max_points of
// them.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "engine/core/errors.h"
#include "engine/planning/cam_import.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  namespace planning = utcell::planning;
  constexpr size_t kMaxPoints = 1000;
  std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    auto points = planning::ParseCamCsv(text, kMaxPoints);
    if (points.empty() || points.size() > kMaxPoints) {
      std::fprintf(stderr, "ParseCamCsv returned %zu points\n", points.size());
      std::abort();
    }
    for (const auto& p : points) {
      bool ok = p.p_W.allFinite() && p.n_W.allFinite() &&
                p.p_W.cwiseAbs().maxCoeff() <= planning::kMaxCamCoordinateMm &&
                std::abs(p.n_W.norm() - 1.0) < 1e-9;
      if (!ok) {
        std::fprintf(stderr, "ParseCamCsv returned a bad point\n");
        std::abort();
      }
    }
  } catch (const utcell::InvalidArgument&) {
  }
  return 0;
}
