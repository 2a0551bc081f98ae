#include "engine/imaging/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "engine/core/errors.h"
#include "engine/imaging/png.h"

namespace utcell::imaging {
namespace {

bool HasNonWhite(const cv::Mat& img, cv::Rect roi) {
  roi &= cv::Rect(0, 0, img.cols, img.rows);
  const cv::Mat part = img(roi);
  for (int y = 0; y < part.rows; ++y) {
    for (int x = 0; x < part.cols; ++x) {
      if (part.at<cv::Vec3b>(y, x) != cv::Vec3b(255, 255, 255)) return true;
    }
  }
  return false;
}

TEST(PlotTest, PalettesRunTheRightWay) {
  // Paper: strong (high) = blue, weak (low) = red, in BGR.
  const cv::Vec3b high = PaletteColor(Palette::kPaper, 1.0);
  const cv::Vec3b low = PaletteColor(Palette::kPaper, 0.0);
  EXPECT_GT(high[0], high[2]);
  EXPECT_GT(low[2], low[0]);
  EXPECT_EQ(PaletteColor(Palette::kGrey, 0.0), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(PaletteColor(Palette::kGrey, 1.0), cv::Vec3b(255, 255, 255));
  EXPECT_EQ(PaletteColor(Palette::kViridis, 0.0), cv::Vec3b(84, 1, 68));
  EXPECT_EQ(PaletteColor(Palette::kViridis, std::nan("")), kNoDataColor);
  EXPECT_EQ(ParsePalette("paper"), Palette::kPaper);
  EXPECT_EQ(ParsePalette("gray"), Palette::kGrey);
  EXPECT_THROW(ParsePalette("rainbow"), InvalidArgument);
}

TEST(PlotTest, NiceTicks) {
  const auto t = NiceTicks(0.0, 200.0, 5);
  ASSERT_FALSE(t.empty());
  EXPECT_DOUBLE_EQ(t.front(), 0.0);
  EXPECT_DOUBLE_EQ(t.back(), 200.0);
  EXPECT_DOUBLE_EQ(t[1] - t[0], 50.0);
  const auto u = NiceTicks(-0.33, 0.71, 5);
  for (double v : u) {
    EXPECT_GE(v, -0.33);
    EXPECT_LE(v, 0.71);
  }
  EXPECT_TRUE(NiceTicks(1.0, 1.0).empty());
}

TEST(PlotTest, HeatMapDecodesWithTrueAspectAndDecorations) {
  // 200 × 100 mm box like the paper's, 0.5 mm pitch, with a NaN hole.
  const int rows = 200, cols = 400;
  std::vector<double> values(rows * cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      values[r * cols + c] =
          (r > 80 && r < 120 && c > 180 && c < 220)
              ? std::nan("")
              : -12.0 * std::hypot(r - 100.0, c - 200.0) / 220.0;
    }
  }
  HeatMap map;
  map.rows = rows;
  map.cols = cols;
  map.values = values;
  map.x_min_mm = 0.0;
  map.x_max_mm = 200.0;
  map.y_min_mm = 0.0;
  map.y_max_mm = 100.0;
  map.value_min = -12.0;
  map.value_max = 0.0;
  map.title = "C-scan";
  map.unit_label = "dB";
  map.data_width_px = 600;
  const cv::Mat img = RenderHeatMap(map);
  const std::vector<std::uint8_t> png = EncodePng(img);
  const cv::Mat decoded = DecodePng(png);
  ASSERT_FALSE(decoded.empty());
  EXPECT_EQ(decoded.cols, img.cols);
  EXPECT_EQ(decoded.rows, img.rows);
  EXPECT_EQ(decoded.cols, 80 + 600 + 110);
  EXPECT_GT(decoded.rows, 300);
  // Data region 600 × 300 px at (80, 50): 2:1 like 200 × 100 mm. Its corners
  // are data.
  EXPECT_NE(decoded.at<cv::Vec3b>(51, 81), cv::Vec3b(255, 255, 255));
  EXPECT_NE(decoded.at<cv::Vec3b>(50 + 298, 80 + 598),
            cv::Vec3b(255, 255, 255));
  // Just below the data region the ticks start; further down the background is
  // white in the data column (there is no data beyond 300 px).
  EXPECT_EQ(decoded.at<cv::Vec3b>(50 + 300 + 2, 80 + 300 + 7),
            cv::Vec3b(255, 255, 255));
  // The NaN hole is drawn in the no-data colour (centre of the data region).
  EXPECT_EQ(decoded.at<cv::Vec3b>(50 + 150, 80 + 300), kNoDataColor);
  // Axis labels (left, bottom), title (top) and colour bar (right) are drawn.
  EXPECT_TRUE(HasNonWhite(decoded, cv::Rect(0, 50, 78, 300)));
  EXPECT_TRUE(HasNonWhite(decoded, cv::Rect(80, 352, 600, 50)));
  EXPECT_TRUE(HasNonWhite(decoded, cv::Rect(80, 0, 600, 45)));
  EXPECT_TRUE(HasNonWhite(decoded, cv::Rect(80 + 600 + 20, 50, 90, 300)));
  // The colour bar runs from red (weak, bottom) to blue (strong, top) for
  // "paper".
  const cv::Vec3b bar_top = decoded.at<cv::Vec3b>(52, 80 + 600 + 34);
  const cv::Vec3b bar_bottom = decoded.at<cv::Vec3b>(50 + 297, 80 + 600 + 34);
  EXPECT_GT(bar_top[0], bar_top[2]);
  EXPECT_GT(bar_bottom[2], bar_bottom[0]);
}

// A region much taller than wide (a tube's C-scan over 60 mm of its length,
// 785 mm round) with the server's title: the picture widens so that the
// whole title is drawn, with white margins at both ends.
TEST(PlotTest, ANarrowHeatMapKeepsItsWholeTitle) {
  const std::vector<double> values(4 * 40, -3.0);
  HeatMap map;
  map.rows = 40;
  map.cols = 4;
  map.values = values;
  map.x_max_mm = 60.0;
  map.y_max_mm = 785.0;
  map.value_min = -20.0;
  map.title =
      "0b7f2c1e-4d5a-4c3b-9e8f-7a6b5c4d3e2f: amplitude (dB), range 20 dB";
  map.data_width_px = 800;
  const cv::Mat img = RenderHeatMap(map);
  int baseline = 0;
  const int title_w =
      cv::getTextSize(map.title, cv::FONT_HERSHEY_SIMPLEX, 0.6, 1, &baseline)
          .width;
  ASSERT_GT(title_w, 80 + 61 + 110);  // wider than the plot alone
  EXPECT_GE(img.cols, title_w + 16);
  const cv::Rect band(0, 0, img.cols, 40);
  EXPECT_TRUE(HasNonWhite(img, band));
  EXPECT_FALSE(HasNonWhite(img, cv::Rect(0, 0, 6, 40)));
  EXPECT_FALSE(HasNonWhite(img, cv::Rect(img.cols - 6, 0, 6, 40)));
  // The data region is where it would be without the title.
  EXPECT_NE(img.at<cv::Vec3b>(60, 82), cv::Vec3b(255, 255, 255));
}

TEST(PlotTest, HeatMapRejectsBadInput) {
  std::vector<double> values(6, 0.0);
  HeatMap map;
  map.rows = 2;
  map.cols = 3;
  map.values = values;
  EXPECT_NO_THROW(RenderHeatMap(map));
  map.cols = 4;
  EXPECT_THROW(RenderHeatMap(map), InvalidArgument);
  map.cols = 3;
  map.x_max_mm = map.x_min_mm;
  EXPECT_THROW(RenderHeatMap(map), InvalidArgument);
  map.x_max_mm = 1.0;
  map.value_max = map.value_min;
  EXPECT_THROW(RenderHeatMap(map), InvalidArgument);
}

TEST(PlotTest, LinePlotDrawsCurvesAxesAndLegend) {
  LinePlot plot;
  plot.title = "Joint angles";
  plot.x_label = "point index";
  plot.y_label = "angle (deg)";
  for (int k = 0; k < 3; ++k) {
    Curve c;
    c.name = "joint " + std::to_string(k + 1);
    for (int i = 0; i <= 100; ++i) {
      c.x.push_back(i);
      c.y.push_back(30.0 * std::sin(0.05 * i + k));
    }
    plot.curves.push_back(c);
  }
  const cv::Mat img = RenderLinePlot(plot);
  const cv::Mat decoded = DecodePng(EncodePng(img));
  ASSERT_FALSE(decoded.empty());
  EXPECT_EQ(decoded.cols, 900);
  EXPECT_EQ(decoded.rows, 500);
  // Curve colours appear inside the axes (the first curve's blue, BGR
  // (180,119,31)).
  int blue = 0;
  for (int y = 40; y < 440; ++y) {
    for (int x = 80; x < 880; ++x) {
      if (decoded.at<cv::Vec3b>(y, x) == cv::Vec3b(180, 119, 31)) ++blue;
    }
  }
  EXPECT_GT(blue, 100);
  EXPECT_TRUE(
      HasNonWhite(decoded, cv::Rect(0, 40, 78, 400)));  // y ticks, label
  EXPECT_TRUE(
      HasNonWhite(decoded, cv::Rect(80, 442, 800, 58)));  // x ticks, label
  plot.curves[0].y.pop_back();
  EXPECT_THROW(RenderLinePlot(plot), InvalidArgument);
  EXPECT_THROW(RenderLinePlot(LinePlot{}), InvalidArgument);
}

// The heat map of HeatMapDecodesWithTrueAspectAndDecorations' layout: data
// 600 × 300 px at (80, 50), colour bar 18 px wide at x = 705, 300 px tall.
HeatMap BarTestMap(const std::vector<double>& values) {
  HeatMap map;
  map.rows = 2;
  map.cols = 4;
  map.values = values;
  map.x_max_mm = 200.0;
  map.y_max_mm = 100.0;
  map.data_width_px = 600;
  map.title = "tof";
  return map;
}
constexpr int kBarX = 80 + 600 + 25, kBarW = 18, kBarTop = 50, kBarH = 300;

TEST(PlotTest, AMicroSignIsDrawnAsAuWithADescender) {
  const std::vector<double> values(8, 0.5);
  HeatMap map = BarTestMap(values);
  map.unit_label = "us";
  const cv::Mat us = RenderHeatMap(map);
  map.unit_label = "\u00b5s";
  const cv::Mat micro = RenderHeatMap(map);
  map.unit_label = "\u03bcs";  // the Greek letter: the same picture
  EXPECT_EQ(cv::norm(RenderHeatMap(map), micro, cv::NORM_INF), 0.0);
  ASSERT_EQ(us.size(), micro.size());
  // The two differ only by ink the µ adds, under the colour bar, and that ink
  // reaches below the lowest ink of "us": the descender.
  const cv::Rect label(kBarX - 20, kBarTop + kBarH + 8, kBarW + 40, 24);
  int added = 0, lowest_added = -1, lowest_us = -1;
  for (int y = 0; y < us.rows; ++y) {
    for (int x = 0; x < us.cols; ++x) {
      const bool in_label = label.contains({x, y});
      if (in_label && us.at<cv::Vec3b>(y, x) != cv::Vec3b(255, 255, 255))
        lowest_us = y;
      if (us.at<cv::Vec3b>(y, x) == micro.at<cv::Vec3b>(y, x)) continue;
      EXPECT_TRUE(in_label) << x << ", " << y;
      EXPECT_LT(micro.at<cv::Vec3b>(y, x)[0], us.at<cv::Vec3b>(y, x)[0]);
      ++added;
      lowest_added = y;
    }
  }
  EXPECT_GE(added, 3);
  EXPECT_GE(lowest_added, lowest_us + 2);
}

TEST(PlotTest, ColourBarTicksIncludeBothEnds) {
  // A dB C-scan's range: its maximum down 20 dB.
  auto ticks = ColourBarTicks(-16.8, 3.2, 300);
  ASSERT_GE(ticks.size(), 4u);
  EXPECT_EQ(ticks.front(), std::make_pair(-16.8, std::string("-16.8")));
  EXPECT_EQ(ticks.back(), std::make_pair(3.2, std::string("3.2")));
  std::vector<std::string> inner;
  for (std::size_t i = 1; i + 1 < ticks.size(); ++i) {
    inner.push_back(ticks[i].second);
    EXPECT_GT(ticks[i].first, ticks[i - 1].first);
  }
  EXPECT_EQ(inner, (std::vector<std::string>{"-15", "-10", "-5", "0"}));
  // Ends on nice values read as ticks, once each.
  ticks = ColourBarTicks(-20.0, 0.0, 300);
  EXPECT_EQ(ticks.front().second, "-20");
  EXPECT_EQ(ticks.back().second, "0");
  EXPECT_EQ(ticks.size(), 5u);  // -20 -15 -10 -5 0
  // A nice tick nearer an end than kMinTickGapPx gives way to the end.
  ticks = ColourBarTicks(0.0, 10.2, 100);  // 0.2 × 9.8 px from 10
  EXPECT_EQ(ticks.back().second, "10.2");
  EXPECT_NE(ticks[ticks.size() - 2].second, "10");
  EXPECT_TRUE(ColourBarTicks(1.0, 1.0, 300).empty());
}

// Beside the colour bar's top end (at y = kBarTop) a tick and its label are
// drawn although the range ends between nice values; so at the bottom end.
TEST(PlotTest, TheColourBarIsLabelledAtBothEnds) {
  const std::vector<double> values(8, -5.0);
  HeatMap map = BarTestMap(values);
  map.value_min = -16.8;
  map.value_max = 3.2;  // nearest nice ticks 48 px and 27 px inside the ends
  const cv::Mat img = RenderHeatMap(map);
  const int label_x = kBarX + kBarW + 6;
  EXPECT_TRUE(HasNonWhite(img, cv::Rect(label_x, kBarTop - 5, 40, 11)));
  EXPECT_TRUE(HasNonWhite(img, cv::Rect(label_x, kBarTop + kBarH - 5, 40, 11)));
  // The tick marks themselves, at the ends' rows.
  EXPECT_EQ(img.at<cv::Vec3b>(kBarTop, kBarX + kBarW + 2), cv::Vec3b(0, 0, 0));
  EXPECT_EQ(img.at<cv::Vec3b>(kBarTop + kBarH, kBarX + kBarW + 2),
            cv::Vec3b(0, 0, 0));
}

TEST(PlotTest, CurveColoursAreDistinctForEightCurves) {
  for (std::size_t i = 0; i < 8; ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GT(cv::norm(CurveColor(i) - CurveColor(j)), 60.0) << i << j;
    }
    EXPECT_NE(CurveColor(i), cv::Scalar(255, 255, 255));
  }
  EXPECT_EQ(CurveColor(8), CurveColor(0));
}

LinePlot SixJoints(const std::string& title) {
  LinePlot plot;
  plot.title = title;
  plot.x_label = "point index";
  plot.y_label = "joint angle (deg)";
  plot.height_px = 400;
  for (int j = 0; j < 6; ++j) {
    Curve c;
    c.name = {'J', static_cast<char>('1' + j)};
    for (int i = 0; i <= 200; ++i) {
      c.x.push_back(i);
      c.y.push_back(40.0 * j + 30.0 * std::sin(0.03 * i + j));
    }
    plot.curves.push_back(c);
  }
  return plot;
}

// The x of the axes' right edge: the rightmost column black over most of the
// rows top … bottom (the curves cross it here and there).
int AxesRight(const cv::Mat& img, int top, int bottom) {
  for (int x = img.cols - 1; x >= 0; --x) {
    int black = 0;
    for (int y = top; y < bottom; ++y)
      black += img.at<cv::Vec3b>(y, x) == cv::Vec3b(0, 0, 0);
    if (black > (bottom - top) * 3 / 4) return x;
  }
  return -1;
}

TEST(PlotTest, TheLegendIsRightOfTheAxesNotOverTheData) {
  const cv::Mat img = RenderLinePlot(SixJoints("six"));
  const int right = AxesRight(img, 45, 335);
  ASSERT_GT(right, 600);
  ASSERT_LT(right, img.cols - 40);
  for (std::size_t i = 0; i < 6; ++i) {
    const cv::Vec3b colour(static_cast<uchar>(CurveColor(i)[0]),
                           static_cast<uchar>(CurveColor(i)[1]),
                           static_cast<uchar>(CurveColor(i)[2]));
    int inside = 0, legend = 0;
    for (int y = 0; y < img.rows; ++y) {
      for (int x = 0; x < img.cols; ++x) {
        if (img.at<cv::Vec3b>(y, x) != colour) continue;
        (x > right ? legend : inside) += 1;
      }
    }
    EXPECT_GT(inside, 100) << "curve " << i;  // its curve, in the axes
    EXPECT_GT(legend, 20) << "curve " << i;   // its swatch, outside them
  }
}

TEST(PlotTest, PanelsStackOnePlotPerPanel) {
  const std::vector<LinePlot> panels = {SixJoints("master"),
                                        SixJoints("slave")};
  const cv::Mat img = RenderLinePanels(panels);
  EXPECT_EQ(img.cols, 900);
  EXPECT_EQ(img.rows, 800);
  // Each half is its own plot: its axes and the six curves in it.
  for (int half = 0; half < 2; ++half) {
    const cv::Mat panel = img(cv::Rect(0, 400 * half, 900, 400));
    EXPECT_EQ(cv::norm(panel, RenderLinePlot(panels[half]), cv::NORM_INF), 0.0);
    EXPECT_GT(AxesRight(panel, 45, 335), 600) << half;
  }
  std::vector<LinePlot> uneven = panels;
  uneven[1].width_px = 800;
  EXPECT_THROW(RenderLinePanels(uneven), InvalidArgument);
  EXPECT_THROW(RenderLinePanels({}), InvalidArgument);
}

}  // namespace
}  // namespace utcell::imaging
