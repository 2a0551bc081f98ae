#include "storage/sample_codec.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>

namespace utcell::storage {
namespace {

constexpr std::size_t Blocks(std::size_t samples) {
  return (samples + kBitpackBlock - 1) / kBitpackBlock;
}

// Zigzag: small magnitudes of either sign become small unsigned values.
constexpr std::uint16_t Zigzag(std::int16_t v) {
  return static_cast<std::uint16_t>(static_cast<std::uint16_t>(v) << 1) ^
         static_cast<std::uint16_t>(v >> 15);
}

constexpr std::int16_t Unzigzag(std::uint16_t z) {
  return static_cast<std::int16_t>(
      static_cast<std::uint16_t>(z >> 1) ^
      static_cast<std::uint16_t>(-static_cast<int>(z & 1u)));
}

// The bytes of a block as little-endian 32-bit words: 32 values of b bits
// are exactly b words, so a word never straddles two blocks.
inline void Store32(std::byte* o, std::uint32_t w) {
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(o, &w, 4);
  } else {
    for (int i = 0; i < 4; ++i) o[i] = static_cast<std::byte>(w >> (8 * i));
  }
}

inline std::uint32_t Load32(const std::byte* p) {
  std::uint32_t w = 0;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(&w, p, 4);
  } else {
    for (int i = 0; i < 4; ++i)
      w |= std::to_integer<std::uint32_t>(p[i]) << (8 * i);
  }
  return w;
}

// One block at a width known at compile time: with the loop unrolled every
// shift and every word boundary is a constant, so a block is straight-line
// code (the general loop paid a data-dependent branch per byte).
template <int B>
std::byte* PackBlock(const std::uint16_t* z, std::byte* o) {
  std::uint64_t bits = 0;
  int held = 0;
#pragma GCC unroll 32
  for (std::size_t k = 0; k < kBitpackBlock; ++k) {
    bits |= static_cast<std::uint64_t>(z[k]) << held;
    held += B;
    if (held >= 32) {
      Store32(o, static_cast<std::uint32_t>(bits));
      o += 4;
      bits >>= 32;
      held -= 32;
    }
  }
  return o;
}

template <int B>
const std::byte* UnpackBlock(const std::byte* p, std::int16_t* out) {
  constexpr std::uint64_t kMask = (std::uint64_t{1} << B) - 1;
  std::uint64_t bits = 0;
  int held = 0;
#pragma GCC unroll 32
  for (std::size_t k = 0; k < kBitpackBlock; ++k) {
    if (held < B) {
      bits |= static_cast<std::uint64_t>(Load32(p)) << held;
      p += 4;
      held += 32;
    }
    out[k] = Unzigzag(static_cast<std::uint16_t>(bits & kMask));
    bits >>= B;
    held -= B;
  }
  return p;
}

using PackFn = std::byte* (*)(const std::uint16_t*, std::byte*);
using UnpackFn = const std::byte* (*)(const std::byte*, std::int16_t*);

template <std::size_t... B>
constexpr std::array<PackFn, sizeof...(B)> PackTable(
    std::index_sequence<B...>) {
  return {&PackBlock<static_cast<int>(B)>...};
}
template <std::size_t... B>
constexpr std::array<UnpackFn, sizeof...(B)> UnpackTable(
    std::index_sequence<B...>) {
  return {&UnpackBlock<static_cast<int>(B)>...};
}

// Widths 0 … 16 (width 0 packs nothing and unpacks zeros).
constexpr auto kPack = PackTable(std::make_index_sequence<17>());
constexpr auto kUnpack = UnpackTable(std::make_index_sequence<17>());

/// Reads the bit width of the block that starts at sample `i` from `p`
/// (advanced past it) and checks that the block's 4·width bytes follow.
int BlockWidth(const std::byte*& p, const std::byte* end, std::size_t i) {
  if (p == end)
    throw std::runtime_error("bitpack: truncated at sample " +
                             std::to_string(i));
  const int b = std::to_integer<int>(*p++);
  if (b > 16)
    throw std::runtime_error("bitpack: bit width " + std::to_string(b) +
                             " above 16 at sample " + std::to_string(i));
  if (static_cast<std::size_t>(end - p) < static_cast<std::size_t>(4 * b))
    throw std::runtime_error("bitpack: truncated at sample " +
                             std::to_string(i));
  return b;
}

}  // namespace

std::size_t BitpackBound(std::size_t samples) {
  return Blocks(samples) * (1 + kBitpackBlock * 2);
}

std::size_t BitpackEncode(std::span<const std::int16_t> samples,
                          std::span<std::byte> out) {
  const std::size_t n = samples.size();
  if (out.size() < BitpackBound(n))
    throw std::invalid_argument("BitpackEncode: output buffer too small");
  std::byte* o = out.data();
  std::uint16_t z[kBitpackBlock];
  for (std::size_t i = 0; i < n; i += kBitpackBlock) {
    const std::size_t m = std::min(kBitpackBlock, n - i);
    std::uint16_t any = 0;
    for (std::size_t k = 0; k < m; ++k) {
      z[k] = Zigzag(samples[i + k]);
      any |= z[k];
    }
    std::fill(z + m, z + kBitpackBlock, std::uint16_t{0});
    const int b = std::bit_width(any);
    *o++ = static_cast<std::byte>(b);
    o = kPack[static_cast<std::size_t>(b)](z, o);
  }
  return static_cast<std::size_t>(o - out.data());
}

void BitpackDecode(std::span<const std::byte> in, std::span<std::int16_t> out) {
  const std::byte* p = in.data();
  const std::byte* const end = p + in.size();
  const std::size_t n = out.size();
  std::int16_t last[kBitpackBlock];
  for (std::size_t i = 0; i < n; i += kBitpackBlock) {
    const int b = BlockWidth(p, end, i);
    const std::size_t m = std::min(kBitpackBlock, n - i);
    // A whole block straight into `out`; a partial last one (its padding
    // included) through a scratch block.
    if (m == kBitpackBlock) {
      p = kUnpack[static_cast<std::size_t>(b)](p, out.data() + i);
    } else {
      p = kUnpack[static_cast<std::size_t>(b)](p, last);
      std::copy_n(last, m, out.data() + i);
    }
  }
  if (p != end)
    throw std::runtime_error("bitpack: " + std::to_string(end - p) +
                             " bytes after the last block");
}

void BitpackDecodeWindow(std::span<const std::byte> in,
                         std::span<std::int16_t> out, std::size_t period,
                         std::size_t first, std::size_t count) {
  if (period == 0 || first > period || count > period - first)
    throw std::invalid_argument(
        "BitpackDecodeWindow: the window [" + std::to_string(first) + ", +" +
        std::to_string(count) + ") does not lie in a record of " +
        std::to_string(period) + " values");
  // Whether the values [i, i + m) of `out` hold one of a window, `lo`
  // being value i's position in its record: their positions lo … lo + m − 1
  // may run into the next record.
  const auto in_window = [&](std::size_t lo, std::size_t m) {
    if (count == 0) return false;
    if (m >= period) return true;
    const std::size_t hi = lo + m;
    return (lo < first + count && first < hi) ||
           (lo < first + count + period && first + period < hi);
  };
  const std::byte* p = in.data();
  const std::byte* const end = p + in.size();
  const std::size_t n = out.size();
  std::int16_t block[kBitpackBlock];
  std::size_t at = 0;  // value i's position in its record
  for (std::size_t i = 0; i < n; i += kBitpackBlock) {
    const int b = BlockWidth(p, end, i);
    const auto bytes = static_cast<std::size_t>(4 * b);
    const std::size_t m = std::min(kBitpackBlock, n - i);
    if (!in_window(at, m)) {
      p += bytes;
    } else if (m == kBitpackBlock && at >= first &&
               at + kBitpackBlock <= first + count) {
      // A whole block in the window: straight into `out`.
      p = kUnpack[static_cast<std::size_t>(b)](p, out.data() + i);
    } else if (period >= kBitpackBlock) {
      // The block's values in a window, and those alone: of the record it
      // starts in (positions at …), then of the next (0 …).
      p = kUnpack[static_cast<std::size_t>(b)](p, block);
      const std::size_t here = std::min(m, period - at);
      const auto copy = [&](std::size_t k0, std::size_t k1, std::size_t r0) {
        // Values k0 … k1 − 1 of the block, at positions r0 … in a record.
        const std::size_t lo =
            std::max(k0, first > r0 ? k0 + (first - r0) : k0);
        const std::size_t hi =
            std::min(k1, first + count > r0 ? k0 + (first + count - r0) : k0);
        if (lo < hi) std::copy(block + lo, block + hi, out.data() + i + lo);
      };
      copy(0, here, at);
      if (here < m) copy(here, m, 0);
    } else {
      p = kUnpack[static_cast<std::size_t>(b)](p, block);
      std::size_t r = at;
      for (std::size_t k = 0; k < m; ++k) {
        if (r >= first && r - first < count) out[i + k] = block[k];
        if (++r == period) r = 0;
      }
    }
    at += kBitpackBlock;
    while (at >= period) at -= period;
  }
  if (p != end)
    throw std::runtime_error("bitpack: " + std::to_string(end - p) +
                             " bytes after the last block");
}

}  // namespace utcell::storage
