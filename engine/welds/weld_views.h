#pragma once

// The weld scan's two views as pictures: the top view (weld length × offset
// from the centre line) and the side view (weld length × depth, the surface
// on top), in dB relative to the DAC, with the indications' boxes.

#include <cstdint>
#include <opencv2/core.hpp>
#include <vector>

#include "engine/welds/weld_scan.h"

namespace utcell::welds {

struct WeldViewOptions {
  double db_min = -30.0;
  double db_max = 12.0;
  int data_width_px = 900;
};

/// Top view: x = s (mm along the weld), y = offset (mm); cells no sample
/// reached are grey. Throws InvalidArgument("db_max") unless db_min < db_max.
cv::Mat RenderTopView(const WeldScanResult& r, const WeldScanSpec& spec,
                      const WeldViewOptions& options = {});
/// Side view (B-scan): x = s, y = −depth (0 at the outer surface, −wall at
/// the inner).
cv::Mat RenderSideView(const WeldScanResult& r, const WeldScanSpec& spec,
                       const WeldViewOptions& options = {});

}  // namespace utcell::welds
