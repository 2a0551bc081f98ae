#include "engine/imaging/png.h"

#include <gtest/gtest.h>

#include <cstring>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "engine/core/errors.h"

namespace utcell::imaging {
namespace {

cv::Mat Noise(int rows, int cols, int type, unsigned seed) {
  cv::Mat img(rows, cols, type);
  std::mt19937 rng(seed);
  for (int y = 0; y < rows; ++y) {
    auto* row = img.ptr<std::uint8_t>(y);
    for (std::size_t i = 0; i < img.cols * img.elemSize(); ++i)
      row[i] = static_cast<std::uint8_t>(rng());
  }
  return img;
}

// The chunk types of a PNG stream, in order.
std::vector<std::string> Chunks(const std::vector<std::uint8_t>& png) {
  std::vector<std::string> names;
  for (std::size_t at = 8; at + 8 <= png.size();) {
    const std::uint32_t length = std::uint32_t{png[at]} << 24 |
                                 std::uint32_t{png[at + 1]} << 16 |
                                 std::uint32_t{png[at + 2]} << 8 | png[at + 3];
    names.emplace_back(reinterpret_cast<const char*>(&png[at + 4]), 4);
    at += 12 + length;
  }
  return names;
}

TEST(Png, ColourImagesRoundTripExactly) {
  const cv::Mat img = Noise(37, 53, CV_8UC3, 1);
  const std::vector<std::uint8_t> png = EncodePng(img);
  ASSERT_GE(png.size(), 8u);
  EXPECT_EQ(std::memcmp(png.data(), "\x89PNG\r\n\x1a\n", 8), 0);
  const cv::Mat back = DecodePng(png);
  ASSERT_EQ(back.type(), CV_8UC3);
  ASSERT_EQ(back.size(), img.size());
  EXPECT_EQ(cv::norm(back, img, cv::NORM_INF), 0.0);
  // BGR in memory is RGB in the file: a blue pixel stays blue.
  cv::Mat blue(1, 1, CV_8UC3, cv::Scalar(255, 0, 0));
  EXPECT_EQ(DecodePng(EncodePng(blue)).at<cv::Vec3b>(0, 0),
            cv::Vec3b(255, 0, 0));
}

TEST(Png, GreyAndRegionsOfLargerImagesEncodeToo) {
  const cv::Mat grey = Noise(20, 30, CV_8UC1, 2);
  const cv::Mat back = DecodePng(EncodePng(grey));
  ASSERT_EQ(back.size(), grey.size());
  for (int y = 0; y < grey.rows; ++y) {
    for (int x = 0; x < grey.cols; ++x) {
      const std::uint8_t v = grey.at<std::uint8_t>(y, x);
      ASSERT_EQ(back.at<cv::Vec3b>(y, x), cv::Vec3b(v, v, v)) << x << "," << y;
    }
  }
  // A region's rows are not contiguous in memory.
  const cv::Mat whole = Noise(40, 60, CV_8UC3, 3);
  const cv::Mat part = whole(cv::Rect(7, 5, 31, 22));
  ASSERT_FALSE(part.isContinuous());
  EXPECT_EQ(cv::norm(DecodePng(EncodePng(part)), part, cv::NORM_INF), 0.0);
}

TEST(Png, TheSameImageGivesTheSameBytes) {
  const cv::Mat img = Noise(64, 64, CV_8UC3, 4);
  const std::vector<std::uint8_t> a = EncodePng(img);
  EXPECT_EQ(EncodePng(img.clone()), a);
  EXPECT_EQ(EncodePngString(img), std::string(a.begin(), a.end()));
  // Nothing that changes between runs: no time stamp, no text.
  const std::vector<std::string> chunks = Chunks(a);
  ASSERT_FALSE(chunks.empty());
  EXPECT_EQ(chunks.front(), "IHDR");
  EXPECT_EQ(chunks.back(), "IEND");
  for (const std::string& name : chunks) {
    EXPECT_NE(name, "tIME");
    EXPECT_NE(name, "tEXt");
    EXPECT_NE(name, "zTXt");
    EXPECT_NE(name, "iTXt");
  }
}

TEST(Png, RefusesWhatItCannotEncodeOrDecode) {
  EXPECT_THROW(EncodePng(cv::Mat()), InvalidArgument);
  EXPECT_THROW(EncodePng(cv::Mat(4, 4, CV_16UC1, cv::Scalar(0))),
               InvalidArgument);
  EXPECT_THROW(EncodePng(cv::Mat(4, 4, CV_8UC4, cv::Scalar(0))),
               InvalidArgument);
  try {
    DecodePng(std::string_view("GIF89a, not a PNG"));
    ADD_FAILURE() << "decoded a GIF header";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "png");
  }
  std::vector<std::uint8_t> cut = EncodePng(Noise(32, 32, CV_8UC3, 5));
  cut.resize(cut.size() / 2);
  EXPECT_THROW(DecodePng(cut), InvalidArgument);
  EXPECT_THROW(DecodePng(std::span<const std::uint8_t>()), InvalidArgument);
}

}  // namespace
}  // namespace utcell::imaging
