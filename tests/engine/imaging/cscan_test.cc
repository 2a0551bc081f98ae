#include "engine/imaging/cscan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <map>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "engine/core/errors.h"
#include "engine/imaging/png.h"

namespace utcell::imaging {
namespace {

// Seed 000 §5.2 raster: 200 × 100 mm at 0.5 mm, positions with 0.05 mm rms
// error as the position board reports them.
std::vector<CscanSample> BoxRaster(std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> jitter(0.0, 0.05);
  std::vector<CscanSample> s;
  for (int j = 0; j <= 200; ++j) {
    for (int i = 0; i <= 400; ++i) {
      const double u = 10.0 + 0.5 * i, v = 20.0 + 0.5 * j;
      s.push_back({u + jitter(rng), v + jitter(rng), -0.01 * u - 0.02 * v});
    }
  }
  return s;
}

TEST(CscanTest, DerivedGridCoversTheRasterAtItsPitch) {
  const auto samples = BoxRaster(1);
  const GridSpec g = DeriveGridSpec(samples, 0.5, 0.5);
  EXPECT_NEAR(g.u0_mm, 10.0, 0.25);
  EXPECT_NEAR(g.v0_mm, 20.0, 0.25);
  EXPECT_EQ(g.width, 401);
  EXPECT_EQ(g.height, 201);
  EXPECT_EQ(g.pitch_u_mm, 0.5);
  GriddingStats st;
  const Cscan c = GridSamples(samples, g, Quantity::kAmplitudeDb, {}, &st);
  EXPECT_EQ(st.placed, samples.size());
  EXPECT_EQ(st.dropped, 0u);
  // One sample per cell with 0.05 mm jitter: every cell holds exactly its
  // own point's value.
  EXPECT_EQ(st.empty_cells, 0u);
  for (int r = 0; r < g.height; r += 37) {
    for (int col = 0; col < g.width; col += 53) {
      const double u = 10.0 + 0.5 * col, v = 20.0 + 0.5 * r;
      EXPECT_NEAR(c.at(col, r), -0.01 * u - 0.02 * v, 1e-12);
    }
  }
  EXPECT_THROW(DeriveGridSpec({}, 0.5, 0.5), InvalidArgument);
  EXPECT_THROW(DeriveGridSpec(samples, 0.0, 0.5), InvalidArgument);
  EXPECT_THROW(DeriveGridSpec(samples, 0.5, 0.5, -1.0), InvalidArgument);
  EXPECT_THROW(DeriveGridSpec(samples, 1e-6, 1e-6), InvalidArgument);
}

// The builder takes the lattice's phase from the first sample it is given,
// DeriveGridSpec's samples from the first of theirs: any order of the same
// samples places the same grid, to rounding.
TEST(CscanTest, TheLatticeDoesNotDependOnTheSamplesOrder) {
  auto samples = BoxRaster(2);
  const GridSpec forward = DeriveGridSpec(samples, 0.5, 0.5);
  std::mt19937_64 rng(3);
  std::shuffle(samples.begin(), samples.end(), rng);
  GridSpecBuilder builder(0.5, 0.5);
  for (const CscanSample& s : samples) builder.Add(s.u_mm, s.v_mm);
  builder.Add(std::nan(""), 1.0);  // skipped
  EXPECT_EQ(builder.count(), samples.size());
  const GridSpec shuffled = builder.Build();
  EXPECT_NEAR(shuffled.u0_mm, forward.u0_mm, 1e-9);
  EXPECT_NEAR(shuffled.v0_mm, forward.v0_mm, 1e-9);
  EXPECT_EQ(shuffled.width, forward.width);
  EXPECT_EQ(shuffled.height, forward.height);
  EXPECT_THROW(GridSpecBuilder(0.5, 0.5).Build(), InvalidArgument);
  EXPECT_THROW(GridSpecBuilder(-0.5, 0.5), InvalidArgument);
}

// A C-scan built one sample at a time is GridSamples' of the same samples in
// the same order, and Build leaves the builder empty.
TEST(CscanTest, TheBuilderGridsLikeGridSamples) {
  const auto samples = BoxRaster(4);
  const GridSpec g = DeriveGridSpec(samples, 0.5, 0.5);
  GriddingStats expected_stats;
  const Cscan expected =
      GridSamples(samples, g, Quantity::kTimeOfFlightUs,
                  {.combine = CellCombine::kMax}, &expected_stats);
  CscanBuilder builder(g, Quantity::kTimeOfFlightUs,
                       {.combine = CellCombine::kMax});
  for (const CscanSample& s : samples) builder.Add(s.u_mm, s.v_mm, s.value);
  builder.Add(1e6, 1e6, 1.0);  // outside: dropped
  const Cscan built = builder.Build();
  EXPECT_EQ(built.quantity, Quantity::kTimeOfFlightUs);
  ASSERT_EQ(built.values.size(), expected.values.size());
  for (std::size_t k = 0; k < built.values.size(); ++k) {
    if (std::isnan(expected.values[k]))
      EXPECT_TRUE(std::isnan(built.values[k])) << k;
    else
      EXPECT_EQ(built.values[k], expected.values[k]) << k;
  }
  EXPECT_EQ(builder.stats().placed, expected_stats.placed);
  EXPECT_EQ(builder.stats().dropped, expected_stats.dropped + 1);
  EXPECT_EQ(builder.stats().empty_cells, expected_stats.empty_cells);
  builder.Add(samples[0].u_mm, samples[0].v_mm, 1.0);  // no grid any more
  EXPECT_TRUE(builder.Build().values.empty());
  EXPECT_THROW(CscanBuilder(GridSpec{}, Quantity::kAmplitudeDb),
               InvalidArgument);
}

TEST(CscanTest, CellsAverageOrTakeTheMaxAndEmptyCellsAreNaN) {
  GridSpec g{0.0, 0.0, 1.0, 2.0, 4, 3};
  const std::vector<CscanSample> s = {
      {0.1, 0.2, 1.0},          {-0.4, 0.9, 3.0},  // cell (0, 0) twice
      {3.0, 4.0, 7.0},                             // cell (3, 2)
      {4.6, 0.0, 9.0},                             // beyond u: dropped
      {1.0, std::nan(""), 1.0},                    // dropped
  };
  GriddingStats st;
  const Cscan mean = GridSamples(s, g, Quantity::kTimeOfFlightUs, {}, &st);
  EXPECT_DOUBLE_EQ(mean.at(0, 0), 2.0);
  EXPECT_DOUBLE_EQ(mean.at(3, 2), 7.0);
  EXPECT_TRUE(std::isnan(mean.at(1, 1)));  // never 0
  EXPECT_EQ(st.placed, 3u);
  EXPECT_EQ(st.dropped, 2u);
  EXPECT_EQ(st.empty_cells, 10u);
  GriddingOptions o;
  o.combine = CellCombine::kMax;
  EXPECT_DOUBLE_EQ(GridSamples(s, g, Quantity::kTimeOfFlightUs, o).at(0, 0),
                   3.0);
  g.width = 0;
  EXPECT_THROW(GridSamples(s, g, Quantity::kAmplitudeDb), InvalidArgument);
}

TEST(CscanTest, RandomSamplesAverageLikeBruteForce) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> pos(-1.0, 21.0), val(-30.0, 0.0);
  std::vector<CscanSample> s(5000);
  for (auto& x : s) x = {pos(rng), pos(rng), val(rng)};
  const GridSpec g{0.0, 0.0, 0.75, 0.75, 27, 27};
  const Cscan c = GridSamples(s, g, Quantity::kAmplitudeDb);
  std::map<std::pair<long, long>, std::pair<double, int>> brute;
  for (const auto& x : s) {
    const long cu = std::lround(x.u_mm / 0.75), cv = std::lround(x.v_mm / 0.75);
    if (cu < 0 || cu >= 27 || cv < 0 || cv >= 27) continue;
    auto& b = brute[{cu, cv}];
    b.first += x.value;
    ++b.second;
  }
  for (int r = 0; r < 27; ++r) {
    for (int col = 0; col < 27; ++col) {
      const auto it = brute.find({col, r});
      if (it == brute.end()) {
        EXPECT_TRUE(std::isnan(c.at(col, r)));
      } else {
        EXPECT_NEAR(c.at(col, r), it->second.first / it->second.second, 1e-9);
      }
    }
  }
}

TEST(CscanTest, PeriodicVWrapsAroundTheTube) {
  // Seed 000 §5.3: OD 250 mm, 0.75 mm pitch all around: 1047 cells; the
  // pitch is adjusted so they tile the circumference exactly.
  const double period = std::numbers::pi * 250.0;
  std::vector<CscanSample> s;
  for (int j = 0; j < 1047; ++j) {
    for (int i = 0; i < 3; ++i) {
      s.push_back({0.75 * i, j * period / 1047.0, static_cast<double>(j)});
    }
  }
  const GridSpec g = DeriveGridSpec(s, 0.75, 0.75, period);
  EXPECT_EQ(g.height, 1047);
  EXPECT_NEAR(g.height * g.pitch_v_mm, period, 1e-9);
  EXPECT_EQ(g.width, 3);
  GriddingOptions o;
  o.v_period_mm = period;
  // A sample just below the seam (v = period − 0.1) and one a full turn on
  // land in row 0 with the v = 0 samples.
  s.push_back({0.0, period - 0.1, 10.0});
  s.push_back({0.0, period + 0.2, 10.0});
  GriddingStats st;
  const Cscan c = GridSamples(s, g, Quantity::kAmplitudeDb, o, &st);
  EXPECT_EQ(st.dropped, 0u);
  EXPECT_NEAR(c.at(0, 0), 20.0 / 3.0, 1e-12);
  EXPECT_NEAR(c.at(1, 0), 0.0, 1e-12);
  EXPECT_NEAR(c.at(2, 1046), 1046.0, 1e-12);
}

// The CSV's numbers are printf's %.6g, byte for byte, whatever their
// magnitude, sign or rounding.
TEST(CscanTest, CsvNumbersArePrintfsSixSignificantDigits) {
  std::vector<double> values = {
      0.0,      -0.0,      1.0,      -1.0,          0.5,      1e-5,      -1e-5,
      9.999995, 9.9999949, 123456.5, 1234567.,      1e300,    -4.9e-324, 2.5e-7,
      100000.0, 999999.5,  0.0001,   0.00009999995, -12.34565};
  std::uint64_t bits = 0x9e3779b97f4a7c15ULL;
  for (int i = 0; i < 3000; ++i) {  // doubles of every exponent
    bits = bits * 6364136223846793005ULL + 1442695040888963407ULL;
    double v = 0;
    std::memcpy(&v, &bits, sizeof v);
    if (std::isfinite(v)) values.push_back(v);
    values.push_back(-40.0 + 1e-4 * static_cast<double>(i) * 7.31);
  }
  Cscan c;
  c.grid = {0.0, 0.0, 1.0, 1.0, static_cast<int>(values.size()), 1};
  c.values = values;
  const std::string csv = CscanCsv(c);
  std::string expected = "0";  // the row's v
  for (double v : values) {
    char buf[64];
    std::snprintf(buf, sizeof buf, ",%.6g", v);
    expected += buf;
  }
  expected += '\n';
  ASSERT_GT(csv.size(), expected.size());
  EXPECT_EQ(csv.substr(csv.size() - expected.size()), expected);
}

TEST(CscanTest, CsvHoldsTheSameGrid) {
  Cscan c;
  c.quantity = Quantity::kAmplitudeDb;
  c.grid = {5.0, -2.0, 0.5, 0.25, 3, 2};
  c.values = {-1.5, std::nan(""), -3.25, 0.0, -12.125, -0.5};
  const std::string csv = CscanCsv(c);
  std::istringstream in(csv);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line,
            "# quantity=amplitude,unit=dB,u0_mm=5,v0_mm=-2,pitch_u_mm=0.5,"
            "pitch_v_mm=0.25,width=3,height=2");
  std::getline(in, line);
  EXPECT_EQ(line, "v_mm\\u_mm,5,5.5,6");
  std::getline(in, line);
  EXPECT_EQ(line, "-2,-1.5,,-3.25");
  std::getline(in, line);
  EXPECT_EQ(line, "-1.75,0,-12.125,-0.5");
  EXPECT_FALSE(std::getline(in, line));
  // In pieces, a row at a time: the same text.
  Cscan tall = c;
  tall.grid.height = 500;
  tall.values.resize(3 * 500, -7.0625);
  for (const Cscan* grid : {&c, &tall}) {
    const std::string whole = CscanCsv(*grid);
    for (const std::size_t piece_bytes :
         {std::size_t{1}, std::size_t{64}, std::size_t{1} << 20}) {
      std::string text;
      std::size_t longest = 0;
      WriteCscanCsv(
          *grid,
          [&](std::string_view p) {
            text += p;
            longest = std::max(longest, p.size());
          },
          piece_bytes);
      EXPECT_EQ(text, whole);
      EXPECT_LE(longest, piece_bytes + 256);  // the header line is the longest
    }
  }
  c.values.pop_back();
  EXPECT_THROW(CscanCsv(c), InvalidArgument);
  EXPECT_THROW(WriteCscanCsv(c, [](std::string_view) {}), InvalidArgument);
}

TEST(CscanTest, ColourRangesFollowTheQuantity) {
  Cscan c;
  c.grid = {0, 0, 1, 1, 2, 2};
  c.values = {-4.0, -1.0, std::nan(""), -30.0};
  CscanRenderOptions o;
  o.db_range = 12.0;
  EXPECT_EQ(CscanColorRange(c, o), std::make_pair(-13.0, -1.0));
  o.value_max = 0.0;
  EXPECT_EQ(CscanColorRange(c, o), std::make_pair(-12.0, 0.0));
  o.db_range = 0.0;
  EXPECT_THROW(CscanColorRange(c, o), InvalidArgument);
  c.quantity = Quantity::kAmplitudePercentFsh;
  EXPECT_EQ(CscanColorRange(c, {}), std::make_pair(0.0, 100.0));
  c.quantity = Quantity::kTimeOfFlightUs;
  c.values = {84.0, 85.5, std::nan(""), 84.5};
  EXPECT_EQ(CscanColorRange(c, {}), std::make_pair(84.0, 85.5));
  CscanRenderOptions bad;
  bad.value_min = 90.0;
  EXPECT_THROW(CscanColorRange(c, bad), InvalidArgument);
  EXPECT_STREQ(QuantityName(Quantity::kTimeOfFlightUs), "tof");
  EXPECT_STREQ(QuantityUnit(Quantity::kAmplitudePercentFsh), "% FSH");
  // JSON and CSV say "us"; a picture says "µs".
  EXPECT_STREQ(QuantityUnit(Quantity::kTimeOfFlightUs), "us");
  EXPECT_STREQ(QuantityUnitLabel(Quantity::kTimeOfFlightUs), "\u00b5s");
  EXPECT_STREQ(QuantityUnitLabel(Quantity::kAmplitudeDb), "dB");
}

TEST(CscanTest, PngDecodesWithTheGridsAspectAxesAndColourBar) {
  // The paper's box grid, 401 × 201 cells at 0.5 mm: 200.5 × 100.5 mm of
  // cells. A uniform value gives one colour to find the data region by.
  Cscan c;
  c.quantity = Quantity::kAmplitudeDb;
  c.grid = {0.0, 0.0, 0.5, 0.5, 401, 201};
  c.values.assign(401 * 201, -10.0);
  CscanRenderOptions o;
  o.value_max = 0.0;  // range −20 … 0 dB: −10 dB is the palette's middle
  o.job = "job 42";
  o.data_width_px = 700;
  const std::vector<std::uint8_t> png = CscanPng(c, o);
  const cv::Mat img = DecodePng(png);
  ASSERT_FALSE(img.empty());
  const cv::Vec3b mid = PaletteColor(Palette::kPaper, 0.5);
  cv::Mat mask(img.rows, img.cols, CV_8U, cv::Scalar(0));
  for (int y = 0; y < img.rows; ++y) {
    for (int x = 0; x < img.cols; ++x) {
      if (img.at<cv::Vec3b>(y, x) == mid) mask.at<std::uint8_t>(y, x) = 255;
    }
  }
  cv::Mat labels, stats, centroids;
  const int n =
      cv::connectedComponentsWithStats(mask, labels, stats, centroids);
  ASSERT_GE(n, 2);
  int best = 1;
  for (int l = 2; l < n; ++l) {
    if (stats.at<int>(l, cv::CC_STAT_AREA) >
        stats.at<int>(best, cv::CC_STAT_AREA)) {
      best = l;
    }
  }
  const cv::Rect data(stats.at<int>(best, cv::CC_STAT_LEFT),
                      stats.at<int>(best, cv::CC_STAT_TOP),
                      stats.at<int>(best, cv::CC_STAT_WIDTH),
                      stats.at<int>(best, cv::CC_STAT_HEIGHT));
  EXPECT_EQ(stats.at<int>(best, cv::CC_STAT_AREA), data.area());  // a rectangle
  EXPECT_EQ(data.width, 700);
  EXPECT_NEAR(static_cast<double>(data.width) / data.height, 200.5 / 100.5,
              0.02);
  auto non_white = [&](cv::Rect roi) {
    roi &= cv::Rect(0, 0, img.cols, img.rows);
    int count = 0;
    for (int y = roi.y; y < roi.y + roi.height; ++y) {
      for (int x = roi.x; x < roi.x + roi.width; ++x) {
        if (img.at<cv::Vec3b>(y, x) != cv::Vec3b(255, 255, 255)) ++count;
      }
    }
    return count;
  };
  // Tick labels of the v axis (left), the u axis (below), the title (above).
  EXPECT_GT(non_white({0, data.y, data.x - 2, data.height}), 100);
  EXPECT_GT(non_white({data.x, data.br().y + 2, data.width, 40}), 100);
  EXPECT_GT(non_white({data.x, 0, data.width, data.y - 2}), 50);
  // The colour bar to the right: a column holding many palette colours.
  std::set<int> colours;
  for (int x = data.br().x + 5; x < img.cols; ++x) {
    std::set<int> column;
    for (int y = data.y; y < data.br().y; ++y) {
      const cv::Vec3b p = img.at<cv::Vec3b>(y, x);
      column.insert(p[0] << 16 | p[1] << 8 | p[2]);
    }
    if (column.size() > colours.size()) colours = column;
  }
  EXPECT_GT(colours.size(), 50u);
  // NaN cells are drawn in the no-data grey.
  c.values[200 * 401 + 200] = std::nan("");
  for (int r = 90; r < 110; ++r) {
    for (int col = 190; col < 210; ++col)
      c.values[r * 401 + col] = std::nan("");
  }
  const cv::Mat with_hole = RenderCscan(c, o);
  EXPECT_EQ(with_hole.at<cv::Vec3b>(data.y + data.height / 2,
                                    data.x + data.width / 2),
            kNoDataColor);
}

}  // namespace
}  // namespace utcell::imaging
