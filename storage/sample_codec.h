#pragma once

// A lossless codec for digitizer samples (int16), fast enough to run at the
// acquisition rate: frame-of-reference bit packing. The samples are cut into
// blocks of kBitpackBlock values; each block is stored as one byte b, the
// bit width of its largest zigzag-coded value (0–16), then the kBitpackBlock
// zigzag values in b bits each, least significant bit first (4·b bytes). A
// partial last block is padded with zeros. Away from the pulse an A-scan is
// electronic noise of a few counts, which packs into 3–5 bits a sample: on
// the tube scans of tests/bench/scan_tube.sh this is as small as zstd level 1
// (ratio 3.9) and several times faster (bench_storage BM_Bitpack*: about
// 0.6 µs a 1000-sample A-scan each way).

#include <cstddef>
#include <cstdint>
#include <span>

namespace utcell::storage {

inline constexpr std::size_t kBitpackBlock = 32;

/// Largest encoding of `samples` values (every block at 16 bits).
std::size_t BitpackBound(std::size_t samples);

/// Encodes `samples` into `out` (at least BitpackBound(samples.size())
/// bytes) and returns the bytes written. Throws std::invalid_argument when
/// `out` is too small.
std::size_t BitpackEncode(std::span<const std::int16_t> samples,
                          std::span<std::byte> out);

/// Decodes exactly out.size() samples from `in`. Throws std::runtime_error
/// when `in` is not such an encoding: a width above 16, a truncated block or
/// bytes left over. Never reads outside `in`.
void BitpackDecode(std::span<const std::byte> in, std::span<std::int16_t> out);

/// BitpackDecode of the values in a window of every record alone: `out` is
/// records of `period` values, and only the values [first, first + count)
/// of each are decoded (what BitpackDecode gives there); the others are left
/// as they were. Blocks with no value in a window are skipped, not unpacked,
/// but every block is checked as BitpackDecode checks it, and it throws the
/// same. Throws std::invalid_argument when the window does not lie in a
/// record (first + count > period, or period 0).
void BitpackDecodeWindow(std::span<const std::byte> in,
                         std::span<std::int16_t> out, std::size_t period,
                         std::size_t first, std::size_t count);

}  // namespace utcell::storage
