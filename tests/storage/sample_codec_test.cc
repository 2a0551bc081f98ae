#include "storage/sample_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <vector>

namespace utcell::storage {
namespace {

std::vector<std::byte> Encode(const std::vector<std::int16_t>& x) {
  std::vector<std::byte> out(BitpackBound(x.size()));
  out.resize(BitpackEncode(x, out));
  return out;
}

std::vector<std::int16_t> Decode(const std::vector<std::byte>& in,
                                 std::size_t n) {
  std::vector<std::int16_t> out(n);
  BitpackDecode(in, out);
  return out;
}

TEST(Bitpack, RoundTripsEveryWidthAndLength) {
  std::mt19937 rng(11);
  for (int width = 0; width <= 16; ++width) {
    for (std::size_t n : {0, 1, 31, 32, 33, 64, 1000, 1001}) {
      // Values whose zigzag code needs exactly `width` bits at most.
      const int hi = width == 0 ? 0 : (1 << (width - 1)) - 1;
      const int lo = width == 0 ? 0 : -(1 << (width - 1));
      std::uniform_int_distribution<int> d(lo, hi);
      std::vector<std::int16_t> x(n);
      for (auto& v : x) v = static_cast<std::int16_t>(d(rng));
      const auto enc = Encode(x);
      EXPECT_LE(enc.size(), BitpackBound(n));
      EXPECT_EQ(Decode(enc, n), x) << "width " << width << " n " << n;
    }
  }
}

// The format spelled out bit by bit (sample_codec.h): per block of 32 its
// width byte, then each zigzag value's bits, least significant first, into
// consecutive bits of consecutive bytes, least significant bit first.
std::vector<std::byte> ReferenceEncode(const std::vector<std::int16_t>& x) {
  std::vector<std::byte> out;
  for (std::size_t i = 0; i < x.size(); i += kBitpackBlock) {
    std::uint16_t z[kBitpackBlock] = {};
    std::uint16_t any = 0;
    for (std::size_t k = 0; k < kBitpackBlock && i + k < x.size(); ++k) {
      const auto u = static_cast<std::uint16_t>(x[i + k]);
      z[k] = static_cast<std::uint16_t>((u << 1) ^ (x[i + k] < 0 ? 0xffff : 0));
      any |= z[k];
    }
    int width = 0;
    while (width < 16 && (any >> width) != 0) ++width;
    out.push_back(static_cast<std::byte>(width));
    std::vector<std::byte> block(4 * static_cast<std::size_t>(width));
    std::size_t bit = 0;
    for (std::size_t k = 0; k < kBitpackBlock; ++k) {
      for (int j = 0; j < width; ++j, ++bit) {
        if ((z[k] >> j) & 1u)
          block[bit / 8] |= static_cast<std::byte>(1u << (bit % 8));
      }
    }
    out.insert(out.end(), block.begin(), block.end());
  }
  return out;
}

TEST(Bitpack, EncodesExactlyTheDocumentedLayout) {
  std::mt19937 rng(23);
  for (int width = 0; width <= 16; ++width) {
    for (std::size_t n : {1, 32, 45, 1000}) {
      const int hi = width == 0 ? 0 : (1 << (width - 1)) - 1;
      const int lo = width == 0 ? 0 : -(1 << (width - 1));
      std::uniform_int_distribution<int> d(lo, hi);
      std::vector<std::int16_t> x(n);
      for (auto& v : x) v = static_cast<std::int16_t>(d(rng));
      EXPECT_EQ(Encode(x), ReferenceEncode(x))
          << "width " << width << " n " << n;
    }
  }
  // Blocks of different widths back to back.
  std::vector<std::int16_t> mixed;
  for (int width = 16; width >= 0; --width)
    for (int k = 0; k < 32; ++k)
      mixed.push_back(static_cast<std::int16_t>(
          width == 0 ? 0 : ((k % 2 != 0) ? 1 : -1) * ((1 << (width - 1)) - 1)));
  EXPECT_EQ(Encode(mixed), ReferenceEncode(mixed));
  EXPECT_EQ(Decode(ReferenceEncode(mixed), mixed.size()), mixed);
}

TEST(Bitpack, ExtremesAndBlockSizes) {
  std::vector<std::int16_t> x = {std::numeric_limits<std::int16_t>::min(),
                                 std::numeric_limits<std::int16_t>::max(), 0,
                                 -1, 1};
  EXPECT_EQ(Decode(Encode(x), x.size()), x);
  // One block of zeros is its width byte alone; one of ±1 is 1 + 4·2 bytes.
  EXPECT_EQ(Encode(std::vector<std::int16_t>(32, 0)).size(), 1u);
  EXPECT_EQ(Encode(std::vector<std::int16_t>(32, -1)).size(), 5u);
  std::vector<std::int16_t> pm(32, 1);
  pm[3] = -1;
  EXPECT_EQ(Encode(pm).size(), 9u);
  EXPECT_EQ(Encode(std::vector<std::int16_t>(32, -32768)).size(), 65u);
  EXPECT_EQ(BitpackBound(33), 130u);
}

TEST(Bitpack, NoiseOfOneCountPacksLikeTheStoredScans) {
  // A 1000-sample A-scan: 1 count rms noise and a 2.25 MHz tone burst of
  // 3000 counts sampled at 50 MHz, as the emulated digitizer makes them.
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::vector<std::int16_t> x(1000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double t = (static_cast<double>(i) - 500.0) / 50.0;  // µs
    const double pulse =
        3000.0 * std::exp(-t * t / 0.5) * std::cos(2 * M_PI * 2.25 * t);
    x[i] = static_cast<std::int16_t>(std::lround(pulse + noise(rng)));
  }
  const auto enc = Encode(x);
  EXPECT_EQ(Decode(enc, x.size()), x);
  const double ratio =
      2.0 * static_cast<double>(x.size()) / static_cast<double>(enc.size());
  EXPECT_GT(ratio, 3.0);
  EXPECT_LT(ratio, 5.0);
}

// In a window of every record, the values BitpackDecode gives, and the
// values outside it untouched: records of any length against the blocks of
// 32 (a window in one block, across blocks and across records' seams, at a
// record's start and end, empty, whole), and the same errors for damaged
// input.
TEST(Bitpack, AWindowOfEveryRecordDecodesAsTheWhole) {
  std::mt19937 rng(30);
  for (const std::size_t period : {1u, 7u, 31u, 32u, 33u, 100u, 1000u}) {
    for (const std::size_t records : {1u, 2u, 5u, 64u}) {
      std::vector<std::int16_t> x(period * records);
      for (std::size_t i = 0; i < x.size(); ++i) {
        const int spread = (i / 32) % 3 == 0 ? 3 : 2000;
        x[i] = static_cast<std::int16_t>(
            static_cast<int>(rng() % (2 * spread + 1)) - spread);
      }
      const auto enc = Encode(x);
      const auto whole = Decode(enc, x.size());
      for (int trial = 0; trial < 40; ++trial) {
        const std::size_t first = rng() % (period + 1);
        const std::size_t count = trial == 0   ? 0
                                  : trial == 1 ? period - first
                                               : rng() % (period - first + 1);
        std::vector<std::int16_t> out(x.size(), std::int16_t{-7777});
        BitpackDecodeWindow(enc, out, period, first, count);
        for (std::size_t i = 0; i < x.size(); ++i) {
          const std::size_t r = i % period;
          const bool in = r >= first && r < first + count;
          ASSERT_EQ(out[i], in ? whole[i] : std::int16_t{-7777})
              << period << " " << first << "+" << count << " at " << i;
        }
      }
      std::vector<std::int16_t> out(x.size());
      for (std::size_t len = 0; len < enc.size(); len += 1 + len / 4) {
        const std::vector<std::byte> cut(enc.begin(), enc.begin() + len);
        EXPECT_THROW(BitpackDecodeWindow(cut, out, period, 0, 1),
                     std::runtime_error);
      }
      auto longer = enc;
      longer.push_back(std::byte{0});
      EXPECT_THROW(BitpackDecodeWindow(longer, out, period, 0, 0),
                   std::runtime_error);
    }
  }
  std::vector<std::int16_t> out(10);
  const auto enc = Encode(std::vector<std::int16_t>(10, 1));
  EXPECT_THROW(BitpackDecodeWindow(enc, out, 0, 0, 0), std::invalid_argument);
  EXPECT_THROW(BitpackDecodeWindow(enc, out, 5, 3, 3), std::invalid_argument);
  EXPECT_NO_THROW(BitpackDecodeWindow(enc, out, 5, 5, 0));
}

TEST(Bitpack, MalformedInputThrowsAndNeverOverreads) {
  std::vector<std::int16_t> x(100);
  for (std::size_t i = 0; i < x.size(); ++i)
    x[i] = static_cast<std::int16_t>(i * 37 % 200 - 100);
  const auto enc = Encode(x);
  std::vector<std::int16_t> out(x.size());
  // Every truncation is refused (and ASan checks that nothing is overread).
  for (std::size_t len = 0; len < enc.size(); ++len) {
    const std::vector<std::byte> cut(enc.begin(), enc.begin() + len);
    EXPECT_THROW(BitpackDecode(cut, out), std::runtime_error) << len;
  }
  auto longer = enc;
  longer.push_back(std::byte{0});
  EXPECT_THROW(BitpackDecode(longer, out), std::runtime_error);
  auto wide = enc;
  wide[0] = std::byte{17};
  EXPECT_THROW(BitpackDecode(wide, out), std::runtime_error);
  // Random bytes either decode to something or throw; they never crash.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  int refused = 0;
  for (int k = 0; k < 2000; ++k) {
    std::vector<std::byte> junk(static_cast<std::size_t>(byte(rng)));
    for (auto& b : junk) b = static_cast<std::byte>(byte(rng) % 18);
    std::vector<std::int16_t> small(static_cast<std::size_t>(byte(rng)));
    try {
      BitpackDecode(junk, small);
    } catch (const std::runtime_error&) {
      ++refused;
    }
  }
  EXPECT_GT(refused, 1900);
  std::vector<std::byte> small_out(3);
  EXPECT_THROW(BitpackEncode(x, small_out), std::invalid_argument);
}

}  // namespace
}  // namespace utcell::storage
