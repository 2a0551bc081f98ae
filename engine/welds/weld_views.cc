#include "engine/welds/weld_views.h"

#include <cmath>
#include <limits>
#include <vector>

#include "engine/core/require.h"
#include "engine/imaging/plot.h"

namespace utcell::welds {
namespace {

double Cell(float db) {
  return db <= WeldScanResult::kEmptyDb
             ? std::numeric_limits<double>::quiet_NaN()
             : static_cast<double>(db);
}

void CheckOptions(const WeldViewOptions& o) {
  RequireFinite(o.db_min, "db_min");
  Require(std::isfinite(o.db_max) && o.db_max > o.db_min, "db_max", [&] {
    return ValueMessage("db_max", o.db_max, " dB must exceed db_min");
  });
}

}  // namespace

cv::Mat RenderTopView(const WeldScanResult& r, const WeldScanSpec& spec,
                      const WeldViewOptions& options) {
  CheckOptions(options);
  std::vector<double> values(static_cast<std::size_t>(r.s_count) *
                             r.offset_bins);
  for (int i = 0; i < r.s_count; ++i) {
    for (int b = 0; b < r.offset_bins; ++b) {
      values[static_cast<std::size_t>(b) * r.s_count + i] =
          Cell(r.top_db[static_cast<std::size_t>(i) * r.offset_bins + b]);
    }
  }
  imaging::HeatMap map;
  map.rows = r.offset_bins;
  map.cols = r.s_count;
  map.values = values;
  map.x_min_mm = spec.s_begin_mm - 0.5 * spec.s_step_mm;
  map.x_max_mm = map.x_min_mm + r.s_count * spec.s_step_mm;
  map.y_min_mm = r.offset_origin_mm - 0.5 * spec.offset_bin_mm;
  map.y_max_mm = map.y_min_mm + r.offset_bins * spec.offset_bin_mm;
  map.palette = imaging::Palette::kViridis;
  map.value_min = options.db_min;
  map.value_max = options.db_max;
  map.title = "top view: amplitude re DAC";
  map.unit_label = "dB";
  map.x_label = "s along the weld (mm)";
  map.y_label = "offset (mm)";
  map.data_width_px = options.data_width_px;
  return imaging::RenderHeatMap(map);
}

cv::Mat RenderSideView(const WeldScanResult& r, const WeldScanSpec& spec,
                       const WeldViewOptions& options) {
  CheckOptions(options);
  std::vector<double> values(static_cast<std::size_t>(r.s_count) *
                             r.depth_bins);
  for (int i = 0; i < r.s_count; ++i) {
    for (int b = 0; b < r.depth_bins; ++b) {
      // Row 0 is the picture's bottom: the deepest bin.
      const int row = r.depth_bins - 1 - b;
      values[static_cast<std::size_t>(row) * r.s_count + i] =
          Cell(r.side_db[static_cast<std::size_t>(i) * r.depth_bins + b]);
    }
  }
  imaging::HeatMap map;
  map.rows = r.depth_bins;
  map.cols = r.s_count;
  map.values = values;
  map.x_min_mm = spec.s_begin_mm - 0.5 * spec.s_step_mm;
  map.x_max_mm = map.x_min_mm + r.s_count * spec.s_step_mm;
  map.y_min_mm = -r.depth_bins * spec.depth_bin_mm;
  map.y_max_mm = 0.0;
  map.palette = imaging::Palette::kViridis;
  map.value_min = options.db_min;
  map.value_max = options.db_max;
  map.title = "side view (B-scan): amplitude re DAC";
  map.unit_label = "dB";
  map.x_label = "s along the weld (mm)";
  map.y_label = "-depth (mm)";
  map.data_width_px = options.data_width_px;
  return imaging::RenderHeatMap(map);
}

}  // namespace utcell::welds
