#include "storage/sample_codec.h"

#include <algorithm>
#include <bit>
#include <stdexcept>
#include <string>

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
    // 32 values of b bits are exactly 4·b bytes.
    std::uint64_t bits = 0;
    int held = 0;
    for (std::size_t k = 0; k < kBitpackBlock; ++k) {
      bits |= static_cast<std::uint64_t>(z[k]) << held;
      held += b;
      while (held >= 8) {
        *o++ = static_cast<std::byte>(bits & 0xffu);
        bits >>= 8;
        held -= 8;
      }
    }
  }
  return static_cast<std::size_t>(o - out.data());
}

void BitpackDecode(std::span<const std::byte> in, std::span<std::int16_t> out) {
  const std::byte* p = in.data();
  const std::byte* const end = p + in.size();
  const std::size_t n = out.size();
  for (std::size_t i = 0; i < n; i += kBitpackBlock) {
    if (p == end)
      throw std::runtime_error("bitpack: truncated at sample " +
                               std::to_string(i));
    const int b = std::to_integer<int>(*p++);
    if (b > 16)
      throw std::runtime_error("bitpack: bit width " + std::to_string(b) +
                               " above 16 at sample " + std::to_string(i));
    const auto bytes = static_cast<std::size_t>(4 * b);
    if (static_cast<std::size_t>(end - p) < bytes)
      throw std::runtime_error("bitpack: truncated at sample " +
                               std::to_string(i));
    const std::size_t m = std::min(kBitpackBlock, n - i);
    const std::uint32_t mask = (1u << b) - 1u;
    std::uint64_t bits = 0;
    int held = 0;
    for (std::size_t k = 0; k < m; ++k) {
      while (held < b) {
        bits |= static_cast<std::uint64_t>(std::to_integer<unsigned>(*p++))
                << held;
        held += 8;
      }
      out[i + k] = Unzigzag(static_cast<std::uint16_t>(bits & mask));
      bits >>= b;
      held -= b;
    }
    // The padding of a partial block: skip its bytes.
    const std::size_t used = (m * static_cast<std::size_t>(b) + 7) / 8;
    p += bytes - used;
  }
  if (p != end)
    throw std::runtime_error("bitpack: " + std::to_string(end - p) +
                             " bytes after the last block");
}

}  // namespace utcell::storage
