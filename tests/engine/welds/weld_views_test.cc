#include "engine/welds/weld_views.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"
#include "engine/imaging/plot.h"

namespace utcell::welds {
namespace {

// A 20 × 40 top view and a 20 × 48 side view with one hot cell each.
WeldScanResult Result() {
  WeldScanResult r;
  r.s_count = 20;
  r.offset_bins = 40;
  r.depth_bins = 48;
  r.offset_origin_mm = -10.0;
  r.top_db.assign(20 * 40, WeldScanResult::kEmptyDb);
  r.side_db.assign(20 * 48, -20.0f);
  r.top_db[5 * 40 + 30] = 12.0f;
  r.side_db[5 * 48 + 47] = 12.0f;
  return r;
}

int CountColour(const cv::Mat& image, const cv::Vec3b& colour) {
  int n = 0;
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      if (image.at<cv::Vec3b>(y, x) == colour) ++n;
    }
  }
  return n;
}

TEST(WeldViewsTest, ViewsShowTheirCellsInThePalette) {
  WeldScanSpec spec;
  spec.s_begin_mm = 0.0;
  spec.s_step_mm = 1.0;
  spec.offset_bin_mm = 0.5;
  spec.depth_bin_mm = 0.25;
  const cv::Mat top = RenderTopView(Result(), spec);
  const cv::Mat side = RenderSideView(Result(), spec);
  ASSERT_EQ(top.type(), CV_8UC3);
  const cv::Vec3b hot = imaging::PaletteColor(imaging::Palette::kViridis, 1.0);
  // The hot cell and the colour bar's top carry the top colour.
  EXPECT_GT(CountColour(top, hot),
            CountColour(RenderTopView(
                            [] {
                              WeldScanResult r = Result();
                              r.top_db[5 * 40 + 30] = WeldScanResult::kEmptyDb;
                              return r;
                            }(),
                            spec),
                        hot));
  EXPECT_GT(CountColour(top, imaging::kNoDataColor), 1000);
  // Every side-view cell has data (a few anti-aliased text pixels match).
  EXPECT_LT(CountColour(side, imaging::kNoDataColor), 200);
  EXPECT_GT(CountColour(side, hot), 0);
  EXPECT_THROW(RenderTopView(Result(), spec, {.db_min = 5, .db_max = 5}),
               InvalidArgument);
}

}  // namespace
}  // namespace utcell::welds
