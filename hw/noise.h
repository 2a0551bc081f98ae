#pragma once

// Counter-based random numbers for the emulators: every value depends only on
// (seed, stream, counter), so that a record is the same whatever was computed
// before it (resume, realtime vs fast clock).

#include <cmath>
#include <cstdint>

namespace utcell::hw {

/// SplitMix64 finaliser (a bijective 64-bit mix).
inline std::uint64_t Mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

/// Key of value `counter` in stream `stream` of a seed.
inline std::uint64_t NoiseKey(std::uint64_t seed, std::uint64_t stream,
                              std::uint64_t counter) {
  return Mix64(Mix64(seed ^ Mix64(stream)) + counter);
}

/// Uniform in [0, 1).
inline double Uniform01(std::uint64_t key) {
  return static_cast<double>(Mix64(key) >> 11) * 0x1.0p-53;
}

/// Standard normal (Box–Muller on two uniforms derived from key).
inline double StandardNormal(std::uint64_t key) {
  const double u1 = 1.0 - Uniform01(key);  // (0, 1]
  const double u2 = Uniform01(key ^ 0x5851f42d4c957f2dULL);
  return std::sqrt(-2.0 * std::log(u1)) *
         std::cos(6.283185307179586476925 * u2);
}

// Streams used by the emulators.
inline constexpr std::uint64_t kStreamCycleJitter = 1;
inline constexpr std::uint64_t kStreamMissedTrigger = 2;
inline constexpr std::uint64_t kStreamPositionNoise = 3;  // + 0..5 (axes)
inline constexpr std::uint64_t kStreamAscanNoise = 16;

}  // namespace utcell::hw
