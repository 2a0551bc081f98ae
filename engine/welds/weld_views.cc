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

// A view along the weld: x = s (one column a grid row of the scan), `rows`
// bins from y_min_mm to y_max_mm, row 0 at the picture's bottom;
// cell_of(i, row) is the dB value of column i, row `row`.
template <typename CellOf>
cv::Mat RenderAlongWeld(const WeldScanResult& r, const WeldScanSpec& spec,
                        const WeldViewOptions& options, int rows,
                        double y_min_mm, double y_max_mm, const char* title,
                        const char* y_label, CellOf cell_of) {
  CheckOptions(options);
  std::vector<double> values(static_cast<std::size_t>(r.s_count) * rows);
  for (int i = 0; i < r.s_count; ++i) {
    for (int row = 0; row < rows; ++row) {
      values[static_cast<std::size_t>(row) * r.s_count + i] =
          Cell(cell_of(i, row));
    }
  }
  imaging::HeatMap map;
  map.rows = rows;
  map.cols = r.s_count;
  map.values = values;
  map.x_min_mm = spec.s_begin_mm - 0.5 * spec.s_step_mm;
  map.x_max_mm = map.x_min_mm + r.s_count * spec.s_step_mm;
  map.y_min_mm = y_min_mm;
  map.y_max_mm = y_max_mm;
  map.palette = imaging::Palette::kViridis;
  map.value_min = options.db_min;
  map.value_max = options.db_max;
  map.title = title;
  map.unit_label = "dB";
  map.x_label = "s along the weld (mm)";
  map.y_label = y_label;
  map.data_width_px = options.data_width_px;
  return imaging::RenderHeatMap(map);
}

}  // namespace

cv::Mat RenderTopView(const WeldScanResult& r, const WeldScanSpec& spec,
                      const WeldViewOptions& options) {
  const double y_min = r.offset_origin_mm - 0.5 * spec.offset_bin_mm;
  return RenderAlongWeld(
      r, spec, options, r.offset_bins, y_min,
      y_min + r.offset_bins * spec.offset_bin_mm, "top view: amplitude re DAC",
      "offset (mm)", [&](int i, int b) {
        return r.top_db[static_cast<std::size_t>(i) * r.offset_bins + b];
      });
}

cv::Mat RenderSideView(const WeldScanResult& r, const WeldScanSpec& spec,
                       const WeldViewOptions& options) {
  // Row 0 is the picture's bottom: the deepest bin.
  return RenderAlongWeld(
      r, spec, options, r.depth_bins, -r.depth_bins * spec.depth_bin_mm, 0.0,
      "side view (B-scan): amplitude re DAC", "-depth (mm)",
      [&](int i, int row) {
        const int b = r.depth_bins - 1 - row;
        return r.side_db[static_cast<std::size_t>(i) * r.depth_bins + b];
      });
}

}  // namespace utcell::welds
