#include "engine/imaging/plot.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "engine/core/errors.h"

namespace utcell::imaging {
namespace {

struct Stop {
  double t;
  double r, g, b;
};

// Piecewise-linear colour maps through published samples of each map.
cv::Vec3b Interpolate(std::span<const Stop> stops, double t) {
  t = std::clamp(t, 0.0, 1.0);
  std::size_t i = 1;
  while (i + 1 < stops.size() && stops[i].t < t) ++i;
  const Stop& a = stops[i - 1];
  const Stop& b = stops[i];
  const double f = b.t > a.t ? (t - a.t) / (b.t - a.t) : 0.0;
  auto mix = [f](double x, double y) {
    return cv::saturate_cast<uchar>(x + f * (y - x));
  };
  return {mix(a.b, b.b), mix(a.g, b.g), mix(a.r, b.r)};
}

// Jet: dark blue → blue → cyan → yellow → red → dark red.
constexpr std::array<Stop, 6> kJet = {{{0.0, 0, 0, 143},
                                       {0.125, 0, 0, 255},
                                       {0.375, 0, 255, 255},
                                       {0.625, 255, 255, 0},
                                       {0.875, 255, 0, 0},
                                       {1.0, 128, 0, 0}}};
// Matplotlib viridis sampled at ninths.
constexpr std::array<Stop, 9> kViridis = {{{0.0, 68, 1, 84},
                                           {0.125, 71, 44, 122},
                                           {0.25, 59, 81, 139},
                                           {0.375, 44, 113, 142},
                                           {0.5, 33, 144, 141},
                                           {0.625, 39, 173, 129},
                                           {0.75, 92, 200, 99},
                                           {0.875, 170, 220, 50},
                                           {1.0, 253, 231, 37}}};

const cv::Scalar kBlack(0, 0, 0);
const cv::Scalar kWhite(255, 255, 255);
constexpr int kFont = cv::FONT_HERSHEY_SIMPLEX;
constexpr double kFontScale = 0.45;
constexpr double kTitleScale = 0.6;

std::string FormatTick(double v, double step) {
  char buffer[32];
  const int decimals =
      step >= 1.0 ? 0
                  : std::min(6, static_cast<int>(std::ceil(-std::log10(step))));
  std::snprintf(buffer, sizeof buffer, "%.*f", decimals,
                std::abs(v) < 1e-12 ? 0.0 : v);
  return buffer;
}

// The Hershey fonts are ASCII only and have no µ, which every time axis
// needs: "µ" (UTF-8 micro sign U+00B5, or Greek mu U+03BC) is laid out as a
// 'u' (the same advance) and drawn as one with a descender on its left stem,
// which is the shape of a µ.
constexpr std::string_view kMicroSign = "\xC2\xB5";
constexpr std::string_view kGreekMu = "\xCE\xBC";

// `text` with each µ replaced by 'u', and the positions of those u's.
struct HersheyText {
  std::string ascii;
  std::vector<std::size_t> mu_at;
};

HersheyText ToHershey(std::string_view text) {
  HersheyText out;
  for (std::size_t i = 0; i < text.size();) {
    const std::string_view rest = text.substr(i);
    if (rest.starts_with(kMicroSign) || rest.starts_with(kGreekMu)) {
      out.mu_at.push_back(out.ascii.size());
      out.ascii += 'u';
      i += 2;
    } else {
      out.ascii += text[i++];
    }
  }
  return out;
}

// Where a 'u' of the font at `scale` has its left stem, relative to the
// glyph's origin (baseline, left): found by drawing one, so that the
// descender sits on the stem whatever the font's metrics.
struct Stem {
  int x = 0, top = 0, bottom = 0;
};

Stem LeftStemOfU(double scale) {
  int baseline = 0;
  const cv::Size size = cv::getTextSize("u", kFont, scale, 1, &baseline);
  cv::Mat ink(3 * size.height + 8, size.width + 8, CV_8U, cv::Scalar(0));
  const cv::Point origin(4, 2 * size.height + 4);
  cv::putText(ink, "u", origin, kFont, scale, cv::Scalar(255), 1, cv::LINE_8);
  for (int x = 0; x < ink.cols; ++x) {
    int top = -1, bottom = -1;
    for (int y = 0; y < ink.rows; ++y) {
      if (ink.at<uchar>(y, x) == 0) continue;
      if (top < 0) top = y;
      bottom = y;
    }
    if (top >= 0) return {x - origin.x, top - origin.y, bottom - origin.y};
  }
  return {};
}

cv::Size TextSize(std::string_view text, double scale, int* baseline) {
  return cv::getTextSize(ToHershey(text).ascii, kFont, scale, 1, baseline);
}

// cv::putText of `text` with its µs drawn (see kMicroSign).
void DrawText(cv::Mat& img, std::string_view text, cv::Point origin,
              double scale, const cv::Scalar& colour) {
  const HersheyText h = ToHershey(text);
  cv::putText(img, h.ascii, origin, kFont, scale, colour, 1, cv::LINE_AA);
  if (h.mu_at.empty()) return;
  const Stem stem = LeftStemOfU(scale);
  // Below the baseline (y = 0; the stem ends above it where the bowl turns)
  // by half the x-height, at least 3 px: as far down as a 'p' reaches.
  const int x_height = stem.bottom - stem.top + 1;
  const int tail = std::max(3, static_cast<int>(std::lround(0.5 * x_height)));
  int baseline = 0;
  const int none = cv::getTextSize("", kFont, scale, 1, &baseline).width;
  for (std::size_t at : h.mu_at) {
    const int advance =
        cv::getTextSize(h.ascii.substr(0, at), kFont, scale, 1, &baseline)
            .width -
        none;
    const int x = origin.x + advance + stem.x;
    cv::line(img, {x, origin.y + stem.top},
             {x, origin.y + std::max(stem.bottom, 0) + tail}, colour, 1,
             cv::LINE_AA);
  }
}

void PutText(cv::Mat& img, const std::string& text, cv::Point anchor,
             double scale, double align_x, double align_y) {
  int baseline = 0;
  const cv::Size size = TextSize(text, scale, &baseline);
  const cv::Point origin(anchor.x - static_cast<int>(align_x * size.width),
                         anchor.y + static_cast<int>(align_y * size.height));
  DrawText(img, text, origin, scale, kBlack);
}

void PutVerticalText(cv::Mat& img, const std::string& text, cv::Point centre) {
  int baseline = 0;
  const cv::Size size = TextSize(text, kFontScale, &baseline);
  cv::Mat label(size.height + baseline + 4, size.width + 4, CV_8UC3, kWhite);
  DrawText(label, text, cv::Point(2, size.height + 2), kFontScale, kBlack);
  cv::Mat rotated;
  cv::rotate(label, rotated, cv::ROTATE_90_COUNTERCLOCKWISE);
  const int x0 = centre.x - rotated.cols / 2;
  const int y0 = centre.y - rotated.rows / 2;
  const cv::Rect roi = cv::Rect(x0, y0, rotated.cols, rotated.rows) &
                       cv::Rect(0, 0, img.cols, img.rows);
  if (roi.area() > 0) {
    rotated(cv::Rect(roi.x - x0, roi.y - y0, roi.width, roi.height))
        .copyTo(img(roi));
  }
}

void Require(bool ok, const char* field, const std::string& message) {
  if (!ok) throw InvalidArgument(field, message);
}

}  // namespace

std::vector<std::pair<double, std::string>> ColourBarTicks(double lo, double hi,
                                                           int bar_px) {
  std::vector<std::pair<double, std::string>> ticks;
  if (!(hi > lo) || bar_px < 1) return ticks;
  const auto nice = NiceTicks(lo, hi, std::max(2, bar_px / 40));
  const double step = nice.size() > 1 ? nice[1] - nice[0] : hi - lo;
  const double px_per_unit = bar_px / (hi - lo);
  // An end on a nice value reads as the ticks do; elsewhere to a fiftieth of
  // the range (3.2 dB of a 20 dB range, 63.1 µs of a 5.6 µs one), so that
  // it is not rounded onto a nice value it is not.
  const auto end_label = [&](double end) {
    const double k = std::round(end / step);
    return FormatTick(end, std::abs(end - k * step) <= 1e-9 * step
                               ? step
                               : std::min(step, (hi - lo) / 50.0));
  };
  ticks.emplace_back(lo, end_label(lo));
  for (double t : nice) {
    if ((t - lo) * px_per_unit < kMinTickGapPx ||
        (hi - t) * px_per_unit < kMinTickGapPx) {
      continue;
    }
    ticks.emplace_back(t, FormatTick(t, step));
  }
  ticks.emplace_back(hi, end_label(hi));
  return ticks;
}

Palette ParsePalette(std::string_view name) {
  if (name == "paper") return Palette::kPaper;
  if (name == "viridis") return Palette::kViridis;
  if (name == "grey" || name == "gray") return Palette::kGrey;
  throw InvalidArgument("palette",
                        "palette \"" + std::string(name) +
                            "\" is unknown; use paper, viridis or grey");
}

cv::Vec3b PaletteColor(Palette palette, double t) {
  if (std::isnan(t)) return kNoDataColor;
  t = std::clamp(t, 0.0, 1.0);
  switch (palette) {
    case Palette::kPaper:
      return Interpolate(kJet, 1.0 - t);  // strong = blue, weak = red
    case Palette::kViridis:
      return Interpolate(kViridis, t);
    case Palette::kGrey: {
      const uchar v = cv::saturate_cast<uchar>(255.0 * t);
      return {v, v, v};
    }
  }
  return kNoDataColor;
}

std::vector<double> NiceTicks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi) || target < 1)
    return ticks;
  const double raw = (hi - lo) / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (step >= raw) break;
  }
  const double first = std::ceil(lo / step - 1e-9) * step;
  for (double v = first; v <= hi + 1e-9 * step; v += step) ticks.push_back(v);
  return ticks;
}

cv::Mat RenderHeatMap(const HeatMap& map) {
  Require(map.rows > 0, "rows", "rows must be > 0");
  Require(map.cols > 0, "cols", "cols must be > 0");
  Require(map.values.size() == static_cast<std::size_t>(map.rows) * map.cols,
          "values",
          "values holds " + std::to_string(map.values.size()) +
              " entries, rows*cols = " +
              std::to_string(static_cast<long long>(map.rows) * map.cols));
  Require(map.x_max_mm > map.x_min_mm, "x_max_mm",
          "x_max_mm must exceed x_min_mm");
  Require(map.y_max_mm > map.y_min_mm, "y_max_mm",
          "y_max_mm must exceed y_min_mm");
  Require(map.value_max > map.value_min, "value_max",
          "value_max must exceed value_min");
  Require(map.data_width_px >= 50 && map.data_width_px <= 8000, "data_width_px",
          "data_width_px must lie in [50, 8000]");
  const double wx = map.x_max_mm - map.x_min_mm;
  const double wy = map.y_max_mm - map.y_min_mm;
  const double px_per_mm = map.data_width_px / std::max(wx, wy);
  const int dw = std::max(1, static_cast<int>(std::lround(wx * px_per_mm)));
  const int dh = std::max(1, static_cast<int>(std::lround(wy * px_per_mm)));
  const int left = 80, right = 110, top = 50, bottom = 60;
  const int height = top + std::max(dh, 120) + bottom;
  // A region narrower than its title (a tube's C-scan over a short length)
  // widens the picture to the right, so that the title is never cut.
  constexpr int kTitleMargin = 8;
  int baseline = 0;
  const int title_w = TextSize(map.title, kTitleScale, &baseline).width;
  const int width = std::max(left + dw + right, title_w + 2 * kTitleMargin);
  cv::Mat img(height, width, CV_8UC3, kWhite);
  const int y0 = top;  // data region top
  const double range = map.value_max - map.value_min;

  // Data: nearest cell per pixel; picture row 0 is y_max.
  for (int py = 0; py < dh; ++py) {
    const int r = std::min(map.rows - 1, (dh - 1 - py) * map.rows / dh);
    cv::Vec3b* row = img.ptr<cv::Vec3b>(y0 + py) + left;
    for (int px = 0; px < dw; ++px) {
      const int c = std::min(map.cols - 1, px * map.cols / dw);
      const double v = map.values[static_cast<std::size_t>(r) * map.cols + c];
      row[px] = std::isnan(v)
                    ? kNoDataColor
                    : PaletteColor(map.palette, (v - map.value_min) / range);
    }
  }
  cv::rectangle(img, cv::Rect(left - 1, y0 - 1, dw + 2, dh + 2), kBlack, 1);

  // Axes in mm.
  for (double t : NiceTicks(map.x_min_mm, map.x_max_mm, std::max(2, dw / 90))) {
    const int x =
        left + static_cast<int>(std::lround((t - map.x_min_mm) * px_per_mm));
    cv::line(img, {x, y0 + dh}, {x, y0 + dh + 5}, kBlack, 1);
    const auto ticks =
        NiceTicks(map.x_min_mm, map.x_max_mm, std::max(2, dw / 90));
    const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
    PutText(img, FormatTick(t, step), {x, y0 + dh + 8}, kFontScale, 0.5, 1.0);
  }
  {
    const auto ticks =
        NiceTicks(map.y_min_mm, map.y_max_mm, std::max(2, dh / 60));
    const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1.0;
    for (double t : ticks) {
      const int y =
          y0 + dh -
          static_cast<int>(std::lround((t - map.y_min_mm) * px_per_mm));
      cv::line(img, {left - 6, y}, {left - 1, y}, kBlack, 1);
      PutText(img, FormatTick(t, step), {left - 9, y}, kFontScale, 1.0, 0.5);
    }
  }
  PutText(img, map.x_label, {left + dw / 2, y0 + dh + 32}, kFontScale, 0.5,
          1.0);
  PutVerticalText(img, map.y_label, {16, y0 + dh / 2});
  // Centred on the data unless an edge would cut it.
  const int title_x = std::clamp(left + dw / 2, kTitleMargin + title_w / 2,
                                 width - kTitleMargin - title_w + title_w / 2);
  PutText(img, map.title, {title_x, 18}, kTitleScale, 0.5, 1.0);

  // Colour bar: value_min at the bottom.
  const int bar_x = left + dw + 25, bar_w = 18;
  const int bar_h = std::max(dh, 120);
  for (int py = 0; py < bar_h; ++py) {
    const double t = 1.0 - (py + 0.5) / bar_h;
    cv::line(img, {bar_x, y0 + py}, {bar_x + bar_w - 1, y0 + py},
             cv::Scalar(PaletteColor(map.palette, t)), 1);
  }
  cv::rectangle(img, cv::Rect(bar_x - 1, y0 - 1, bar_w + 2, bar_h + 2), kBlack,
                1);
  for (const auto& [t, label] :
       ColourBarTicks(map.value_min, map.value_max, bar_h)) {
    const int y =
        y0 + bar_h -
        static_cast<int>(std::lround((t - map.value_min) / range * bar_h));
    cv::line(img, {bar_x + bar_w, y}, {bar_x + bar_w + 4, y}, kBlack, 1);
    PutText(img, label, {bar_x + bar_w + 7, y}, kFontScale, 0.0, 0.5);
  }
  PutText(img, map.unit_label, {bar_x + bar_w / 2, y0 + bar_h + 10}, kFontScale,
          0.5, 1.0);
  return img;
}

cv::Scalar CurveColor(std::size_t index) {
  // Matplotlib's "tab10" less its olive and cyan, which read poorly on white.
  static const std::array<cv::Scalar, 8> kColours = {
      cv::Scalar(180, 119, 31),  cv::Scalar(14, 127, 255),
      cv::Scalar(44, 160, 44),   cv::Scalar(40, 39, 214),
      cv::Scalar(189, 103, 148), cv::Scalar(75, 86, 140),
      cv::Scalar(194, 119, 227), cv::Scalar(127, 127, 127)};
  return kColours[index % kColours.size()];
}

cv::Mat RenderLinePlot(const LinePlot& plot) {
  Require(!plot.curves.empty(), "curves",
          "a line plot needs at least one curve");
  Require(plot.width_px >= 200 && plot.width_px <= 8000, "width_px",
          "width_px must lie in [200, 8000]");
  Require(plot.height_px >= 200 && plot.height_px <= 8000, "height_px",
          "height_px must lie in [200, 8000]");
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (std::size_t i = 0; i < plot.curves.size(); ++i) {
    const Curve& c = plot.curves[i];
    Require(c.x.size() == c.y.size(), "curves",
            "curves[" + std::to_string(i) + "] has " +
                std::to_string(c.x.size()) + " x and " +
                std::to_string(c.y.size()) + " y values");
    for (std::size_t k = 0; k < c.x.size(); ++k) {
      if (!std::isfinite(c.x[k]) || !std::isfinite(c.y[k])) continue;
      x0 = std::min(x0, c.x[k]);
      x1 = std::max(x1, c.x[k]);
      y0 = std::min(y0, c.y[k]);
      y1 = std::max(y1, c.y[k]);
    }
  }
  Require(std::isfinite(x0), "curves", "the curves hold no finite point");
  if (x1 <= x0) x1 = x0 + 1.0;
  if (y1 <= y0) {
    y0 -= 0.5;
    y1 += 0.5;
  }
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  // The legend goes right of the axes, outside them: inside, it hid the
  // data it named.
  int legend_w = 0;
  for (const Curve& c : plot.curves) {
    int baseline = 0;
    legend_w =
        std::max(legend_w, TextSize(c.name, kFontScale, &baseline).width);
  }
  legend_w += 42;  // the colour swatch and the margins
  constexpr int kLegendGap = 12;
  const int left = 80, right = kLegendGap + legend_w + 8, top = 40, bottom = 60;
  const int w = plot.width_px - left - right, h = plot.height_px - top - bottom;
  Require(w >= 100, "width_px",
          "width_px = " + std::to_string(plot.width_px) +
              " leaves the axes under 100 px beside a legend " +
              std::to_string(legend_w) + " px wide");
  cv::Mat img(plot.height_px, plot.width_px, CV_8UC3, kWhite);
  auto to_px = [&](double x, double y) {
    return cv::Point(
        left + static_cast<int>(std::lround((x - x0) / (x1 - x0) * w)),
        top + h - static_cast<int>(std::lround((y - y0) / (y1 - y0) * h)));
  };
  const cv::Scalar grid(225, 225, 225);
  const auto xt = NiceTicks(x0, x1, std::max(2, w / 100));
  const auto yt = NiceTicks(y0, y1, std::max(2, h / 60));
  const double xs = xt.size() > 1 ? xt[1] - xt[0] : 1.0;
  const double ys = yt.size() > 1 ? yt[1] - yt[0] : 1.0;
  for (double t : xt) {
    const cv::Point p = to_px(t, y0);
    cv::line(img, {p.x, top}, {p.x, top + h}, grid, 1);
    cv::line(img, {p.x, top + h}, {p.x, top + h + 5}, kBlack, 1);
    PutText(img, FormatTick(t, xs), {p.x, top + h + 8}, kFontScale, 0.5, 1.0);
  }
  for (double t : yt) {
    const cv::Point p = to_px(x0, t);
    cv::line(img, {left, p.y}, {left + w, p.y}, grid, 1);
    cv::line(img, {left - 5, p.y}, {left, p.y}, kBlack, 1);
    PutText(img, FormatTick(t, ys), {left - 8, p.y}, kFontScale, 1.0, 0.5);
  }
  cv::rectangle(img, cv::Rect(left, top, w + 1, h + 1), kBlack, 1);
  cv::Mat canvas = img(cv::Rect(left, top, w + 1, h + 1));
  for (std::size_t i = 0; i < plot.curves.size(); ++i) {
    const Curve& c = plot.curves[i];
    const cv::Scalar colour = CurveColor(i);
    for (std::size_t k = 1; k < c.x.size(); ++k) {
      if (!std::isfinite(c.x[k - 1] + c.y[k - 1] + c.x[k] + c.y[k])) continue;
      const cv::Point a = to_px(c.x[k - 1], c.y[k - 1]) - cv::Point(left, top);
      const cv::Point b = to_px(c.x[k], c.y[k]) - cv::Point(left, top);
      cv::line(canvas, a, b, colour, 2, cv::LINE_AA);
    }
  }
  const int lx = left + w + kLegendGap, ly = top;
  const int lh = 18 * static_cast<int>(plot.curves.size()) + 6;
  cv::rectangle(img, cv::Rect(lx, ly, legend_w, lh), kBlack, 1);
  for (std::size_t i = 0; i < plot.curves.size(); ++i) {
    const int y = ly + 12 + 18 * static_cast<int>(i);
    cv::line(img, {lx + 6, y}, {lx + 30, y}, CurveColor(i), 2, cv::LINE_AA);
    PutText(img, plot.curves[i].name, {lx + 36, y}, kFontScale, 0.0, 0.5);
  }
  PutText(img, plot.x_label, {left + w / 2, top + h + 32}, kFontScale, 0.5,
          1.0);
  PutVerticalText(img, plot.y_label, {16, top + h / 2});
  PutText(img, plot.title, {left + w / 2, 14}, kTitleScale, 0.5, 1.0);
  return img;
}

cv::Mat RenderLinePanels(std::span<const LinePlot> panels) {
  Require(!panels.empty(), "panels", "a stack of plots needs at least one");
  for (std::size_t i = 1; i < panels.size(); ++i) {
    Require(panels[i].width_px == panels[0].width_px, "panels",
            "panels[" + std::to_string(i) + "] is " +
                std::to_string(panels[i].width_px) + " px wide, panels[0] " +
                std::to_string(panels[0].width_px));
  }
  std::vector<cv::Mat> images;
  for (const LinePlot& panel : panels) images.push_back(RenderLinePlot(panel));
  cv::Mat stacked;
  cv::vconcat(images, stacked);
  return stacked;
}

}  // namespace utcell::imaging
