#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace utcell::imaging {

/// Colour maps. kPaper: jet-like, strong = blue → weak = red, as in seed 000's
/// transmission C-scans (red = defect); kViridis; kGrey (black = low, white =
/// high).
enum class Palette { kPaper, kViridis, kGrey };

/// "paper", "viridis", "grey" (also "gray"). Throws InvalidArgument("palette").
Palette ParsePalette(std::string_view name);

/// Colour (BGR) of a value at fraction t of the range, t clamped to [0, 1]
/// (t = 0: range minimum).
cv::Vec3b PaletteColor(Palette palette, double t);

/// Colour of cells without data (NaN): a neutral light grey.
inline const cv::Vec3b kNoDataColor{200, 200, 200};

/// A row-major grid of values over a rectangle in mm. values[r * cols + c] is
/// the cell centred at x = x_min + (c + ½)(x_max − x_min)/cols, y = y_min + (r
/// + ½)(y_max − y_min)/rows; y grows upward in the picture. NaN = no data.
struct HeatMap {
  int rows = 0;
  int cols = 0;
  std::span<const double> values;
  double x_min_mm = 0.0, x_max_mm = 1.0;
  double y_min_mm = 0.0, y_max_mm = 1.0;
  Palette palette = Palette::kPaper;
  double value_min = 0.0, value_max = 1.0;
  std::string title;
  std::string unit_label;  // under the colour bar, e.g. "dB" or "% FSH"
  std::string x_label = "x (mm)";
  std::string y_label = "y (mm)";
  int data_width_px = 800;  // the data region's longer side is at most this
};

/// Renders the heat map with mm axes (ticks and labels), a colour bar with its
/// unit and the title, on white; the colour bar is ticked at both of its ends
/// (ColourBarTicks). Text may hold "µ" (drawn, though the fonts have no such
/// glyph). The data region keeps the mm aspect ratio (one
/// pixel is the same number of mm along x and y); a title wider than the
/// picture widens it on the right. Throws
/// InvalidArgument("rows"/"cols"/"values"/
/// "x_max_mm"/"y_max_mm"/"value_max"/"data_width_px") for empty or inconsistent
/// input.
cv::Mat RenderHeatMap(const HeatMap& map);

/// One named curve of a line plot (x and y of equal length, >= 2 points; NaN
/// breaks the line).
struct Curve {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
};

struct LinePlot {
  std::vector<Curve> curves;
  std::string title;
  std::string x_label;
  std::string y_label;
  int width_px = 900;
  int height_px = 500;
};

/// Colour (BGR) of the curve `index` of a line plot: 8 distinct colours, then
/// again from the first.
cv::Scalar CurveColor(std::size_t index);

/// Renders the curves with labelled, ticked axes and a legend right of the
/// axes, outside them (curve i in CurveColor(i): up to 8 curves have distinct
/// colours). Axis ranges are the data's, padded 5 % in y. Text may hold "µ"
/// (drawn, though the fonts have no such glyph). Throws
/// InvalidArgument("curves"...) for no curve, a length mismatch or no finite
/// point; ("width_px"/"height_px") below 200 px, or for a width that leaves
/// the axes under 100 px beside the legend.
cv::Mat RenderLinePlot(const LinePlot& plot);

/// RenderLinePlot of each panel, stacked top to bottom in one image (e.g. one
/// panel per robot). Throws InvalidArgument("panels") for none or panels of
/// different width_px, and what RenderLinePlot throws.
cv::Mat RenderLinePanels(std::span<const LinePlot> panels);

/// The ticks of a colour bar `bar_px` pixels long for values lo … hi, with
/// their labels, from lo up: both ends, whatever their values (a reader
/// compares colours with the range's ends, and a dB C-scan's range rarely ends
/// on a nice number), and the NiceTicks between them that lie at least
/// kMinTickGapPx from an end (nearer, their labels would overlap). Empty when
/// hi <= lo or bar_px < 1.
std::vector<std::pair<double, std::string>> ColourBarTicks(double lo, double hi,
                                                           int bar_px);
/// Pixels between the centres of two tick labels of a colour bar.
inline constexpr int kMinTickGapPx = 14;

/// "Nice" axis ticks (steps of 1, 2 or 5 × 10^k) covering [lo, hi], about
/// `target` of them. Empty when hi <= lo.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace utcell::imaging
