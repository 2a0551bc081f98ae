#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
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
/// unit and the title, on white. The data region keeps the mm aspect ratio (one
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

/// Renders the curves with labelled, ticked axes and a legend (curve colours
/// from a fixed qualitative set). Axis ranges are the data's, padded 5 % in y.
/// Throws InvalidArgument("curves"...) for no curve, a length mismatch or no
/// finite point; ("width_px"/"height_px") below 200 px.
cv::Mat RenderLinePlot(const LinePlot& plot);

/// PNG encoding of an 8-bit BGR image. Throws InvalidArgument("image") for an
/// empty one.
std::vector<std::uint8_t> EncodePng(const cv::Mat& image);
std::string EncodePngString(const cv::Mat& image);

/// "Nice" axis ticks (steps of 1, 2 or 5 × 10^k) covering [lo, hi], about
/// `target` of them. Empty when hi <= lo.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace utcell::imaging
