#include "engine/imaging/png.h"

#include <png.h>

#include <stdexcept>
#include <string>

#include "engine/core/errors.h"

namespace utcell::imaging {

std::vector<std::uint8_t> EncodePng(const cv::Mat& image) {
  if (image.empty())
    throw InvalidArgument("image", "cannot encode an empty image");
  if (image.type() != CV_8UC3 && image.type() != CV_8UC1) {
    throw InvalidArgument(
        "image", "PNG encoding takes 8-bit images of 1 or 3 channels, not " +
                     cv::typeToString(image.type()));
  }
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  png.width = static_cast<png_uint_32>(image.cols);
  png.height = static_cast<png_uint_32>(image.rows);
  png.format = image.channels() == 3 ? PNG_FORMAT_BGR : PNG_FORMAT_GRAY;
  // Written once into a buffer of the largest size the stream can have,
  // rather than compressed twice to learn its size first.
  std::vector<std::uint8_t> out(PNG_IMAGE_PNG_SIZE_MAX(png));
  png_alloc_size_t bytes = out.size();
  // The row stride is in components, which are bytes here.
  const int ok = png_image_write_to_memory(
      &png, out.data(), &bytes, /*convert_to_8_bit=*/0, image.data,
      static_cast<png_int_32>(image.step[0]), /*colormap=*/nullptr);
  const std::string message = png.message;
  png_image_free(&png);
  if (!ok) throw std::runtime_error("PNG encoding failed: " + message);
  out.resize(bytes);
  return out;
}

std::string EncodePngString(const cv::Mat& image) {
  const std::vector<std::uint8_t> png = EncodePng(image);
  return std::string(png.begin(), png.end());
}

cv::Mat DecodePng(std::span<const std::uint8_t> bytes) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&png, bytes.data(), bytes.size())) {
    const std::string message = png.message;
    png_image_free(&png);
    throw InvalidArgument("png", "not a readable PNG: " + message);
  }
  if (std::uint64_t{png.width} * png.height > kMaxDecodedPixels) {
    png_image_free(&png);
    throw InvalidArgument("png", "a PNG of " + std::to_string(png.width) +
                                     " × " + std::to_string(png.height) +
                                     " pixels is over the decoder's limit");
  }
  png.format = PNG_FORMAT_BGR;
  cv::Mat out(static_cast<int>(png.height), static_cast<int>(png.width),
              CV_8UC3);
  const png_color white{255, 255, 255};
  if (!png_image_finish_read(&png, &white, out.data,
                             static_cast<png_int_32>(out.step[0]),
                             /*colormap=*/nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw InvalidArgument("png", "not a readable PNG: " + message);
  }
  return out;
}

cv::Mat DecodePng(std::string_view bytes) {
  return DecodePng(std::span<const std::uint8_t>(
      reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()));
}

}  // namespace utcell::imaging
