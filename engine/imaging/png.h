#pragma once

// PNG encoding and decoding with libpng: the server's images (C-scans, beam
// fields, joint plots) need nothing more of an image codec, and OpenCV's
// imgcodecs would pull GDAL and a dozen other codecs into the runtime.

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace utcell::imaging {

/// The PNG of an 8-bit image, CV_8UC3 (BGR) or CV_8UC1 (grey), which may be a
/// region of a larger one. Deterministic: the same pixels give the same bytes
/// (libpng's simplified writer: no time or text chunks, fixed compression).
/// Throws InvalidArgument("image") for an empty image or another type, and
/// std::runtime_error with libpng's message should libpng fail.
std::vector<std::uint8_t> EncodePng(const cv::Mat& image);
/// EncodePng as a byte string (an HTTP body).
std::string EncodePngString(const cv::Mat& image);

/// The pixels of a PNG as CV_8UC3 (BGR): grey is expanded, 16-bit reduced to
/// 8, alpha composited onto white (for tests and tools: the server only
/// writes PNGs). Throws InvalidArgument("png") with libpng's reason for bytes
/// that are not a PNG it can read, or for one over kMaxDecodedPixels.
cv::Mat DecodePng(std::span<const std::uint8_t> png);
/// The most pixels DecodePng allocates for (a PNG header can claim 2^62).
inline constexpr std::uint64_t kMaxDecodedPixels = std::uint64_t{1} << 28;
/// DecodePng of a byte string (an HTTP body).
cv::Mat DecodePng(std::string_view png);

}  // namespace utcell::imaging
