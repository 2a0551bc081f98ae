#include "engine/ultrasound/ascan.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cassert>
#include <cmath>
#include <cstddef>
#include <sstream>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(UTCELL_ASCAN_PORTABLE)
#include <immintrin.h>
#endif

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::ultrasound {
namespace {

// SplitMix64 finaliser: a bijective 64-bit mix, good enough as a counter-based
// generator (each output depends only on its counter).
inline std::uint64_t Mix(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

constexpr double kPi = 3.14159265358979323846;

// Standard normal quantile for p in (0, 0.5]: the Abramowitz–Stegun 26.2.23
// start (|error| < 4.5e-4) refined by two Halley steps on Φ(x) − p, which
// brings it to double precision (the iteration converges cubically).
double LowerNormalQuantile(double p) {
  const double t = std::sqrt(-2.0 * std::log(p));
  double x = -(t - (2.515517 + t * (0.802853 + t * 0.010328)) /
                       (1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308))));
  for (int iter = 0; iter < 2; ++iter) {
    const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
    const double u = e * std::sqrt(2.0 * kPi) * std::exp(0.5 * x * x);
    x -= u / (1.0 + 0.5 * x * u);
  }
  return x;
}

// The quantile function's cells i / 4096 .. (i + 1) / 4096 as a linear
// function of the low 20 bits r: x = c0 + c1 r, in float (2^-24 relative:
// far below any count). The outer 16 cells on each side (p < 1/256, where the
// quantile curves most) are refined into 64 sub-cells each, and the
// outermost 4 sub-cells (p < 2^-16, |x| > 4.17) are solved exactly. That
// keeps |Φ(x) − p| below 2e-6 everywhere (1.7e-6 in cell 16, the worst) and
// within 0.5 % of p in the tails, for one rare branch in 128 samples (and the
// exact solution in 32 768). Built once per process; read-only afterwards.
constexpr int kCellBits = 12;
constexpr std::uint32_t kCells = 1u << kCellBits;
constexpr int kFractionBits = 32 - kCellBits;
constexpr std::uint32_t kFractionMask = (1u << kFractionBits) - 1u;
constexpr std::uint32_t kEdgeCells = 16;  // per side
constexpr int kSubBits = 6;
constexpr int kSubFractionBits = kFractionBits - kSubBits;
constexpr std::uint32_t kSubFractionMask = (1u << kSubFractionBits) - 1u;
constexpr std::uint32_t kExactSubCells = 4;  // p < 2^-16 solved exactly

struct Cell {
  float c0, c1;
};

struct QuantileTables {
  std::vector<Cell> main;  // by cell, for cells 16 .. 4079
  std::vector<Cell> edge;  // by sub-cell (cell << 6 | sub), lower side only
};

// Cell [q(k), q(k + 1)] of 2^fraction_bits inputs r at p = (k + (r + 1/2) /
// 2^fraction_bits) / cells.
Cell MakeCell(double q0, double q1, int fraction_bits) {
  const double slope = (q1 - q0) / static_cast<double>(1u << fraction_bits);
  return {static_cast<float>(q0 + 0.5 * slope), static_cast<float>(slope)};
}

const QuantileTables& Quantiles() {
  static const QuantileTables tables = [] {
    QuantileTables t;
    std::vector<double> q(kCells + 1, 0.0);
    for (std::uint32_t i = 1; i < kCells / 2; ++i) {
      q[i] = LowerNormalQuantile(static_cast<double>(i) / kCells);
      q[kCells - i] = -q[i];
    }
    t.main.assign(kCells, Cell{0.0f, 0.0f});
    for (std::uint32_t i = kEdgeCells; i + kEdgeCells < kCells; ++i) {
      t.main[i] = MakeCell(q[i], q[i + 1], kFractionBits);
    }
    const std::uint32_t subs = kEdgeCells << kSubBits;
    std::vector<double> e(subs + 1, 0.0);
    for (std::uint32_t k = 1; k <= subs; ++k) {
      e[k] = LowerNormalQuantile(static_cast<double>(k) / (kCells << kSubBits));
    }
    t.edge.assign(subs, Cell{0.0f, 0.0f});
    for (std::uint32_t k = 1; k < subs; ++k) {
      t.edge[k] = MakeCell(e[k], e[k + 1], kSubFractionBits);
    }
    return t;
  }();
  return tables;
}

// The outer 16 cells of each side: rare (1 sample in 128).
[[gnu::noinline]] double EdgeDeviate(const Cell* edge, std::uint32_t bits) {
  const bool upper = bits >= kCells / 2 << kFractionBits;
  const std::uint32_t v = upper ? ~bits : bits;  // p → 1 − p
  double x;
  if (v >> kSubFractionBits < kExactSubCells) {
    x = LowerNormalQuantile((static_cast<double>(v) + 0.5) * 0x1.0p-32);
  } else {
    const Cell c = edge[v >> kSubFractionBits];
    x = c.c0 + c.c1 * static_cast<float>(v & kSubFractionMask);
  }
  return upper ? -x : x;
}

inline double Deviate(const Cell* main, const Cell* edge, std::uint32_t bits) {
  const std::uint32_t i = bits >> kFractionBits;
  if (i - kEdgeCells >= kCells - 2u * kEdgeCells) [[unlikely]] {
    return EdgeDeviate(edge, bits);
  }
  const Cell c = main[i];
  return c.c0 + c.c1 * static_cast<float>(bits & kFractionMask);
}

// Table points per sample: at least 16 per sample and 250 per carrier period
// keep the linear-interpolation error below 1e-4 of the peak (0.2 count at
// full scale); an integer number per sample makes every sample of an
// arrival read the same phase.
int TablePhases(const AscanSettings& s, const PulseSpec& pulse) {
  RequireInRange(s.sample_rate_mhz, 1.0, 1000.0, "sample_rate_mhz");
  ValidatePulse(pulse);
  const double per_period = 0.004 / pulse.center_frequency_mhz;  // µs
  const double dt = 1.0 / s.sample_rate_mhz;
  return std::max(16, static_cast<int>(std::ceil(dt / per_period - 1e-9)));
}

// Floor division for a positive divisor.
inline std::int64_t FloorDiv(std::int64_t a, std::int64_t b) {
  const std::int64_t q = a / b;
  return q * b > a ? q - 1 : q;
}

constexpr int kBlock = 256;  // samples per pass (stack workspace)
constexpr std::size_t kMaxPrepared = 16;

}  // namespace

// The block loops of Synthesize, compiled twice where the toolchain can pick
// at load time (an ifunc): for AVX2 (eight 32-bit or four 64-bit lanes) and
// for the baseline x86-64. AVX2 has no FMA (GCC's avx2 target does not
// enable it), so no product is fused: each lane does the scalar code's IEEE
// operations in its order, and the samples are the same bits either way.
// Defining UTCELL_ASCAN_PORTABLE builds the baseline code alone (how the
// bit-for-bit tests are run against it on a machine with AVX2).
#if defined(__x86_64__) && defined(__GLIBC__) && defined(__GNUC__) && \
    !defined(UTCELL_ASCAN_PORTABLE) && !defined(__clang__)
#define UTCELL_SYNTH_TARGET_CLONES \
  __attribute__((target_clones("avx2", "default")))
#else
#define UTCELL_SYNTH_TARGET_CLONES
#endif

namespace synthesis_detail {

// The 32 bits of samples j0 + k, k < n <= kBlock, for the block whose first
// word is word0: sample 2m takes word m's low half, 2m + 1 its high half.
// Integers only, so also for x86-64-v4 (AVX-512DQ's 64-bit lane products,
// and FMA, which is why the floating-point loops have no such clone).
#if defined(__x86_64__) && defined(__GLIBC__) && defined(__GNUC__) && \
    !defined(UTCELL_ASCAN_PORTABLE) && !defined(__clang__)
__attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#endif
void NoiseBits(std::uint64_t word0, int n, std::uint32_t* __restrict bits) {
  const int words = (n + 1) / 2;
  for (int m = 0; m < words; ++m) {
    const std::uint64_t w = Mix(word0 + static_cast<std::uint64_t>(m));
    bits[2 * m] = static_cast<std::uint32_t>(w);
    bits[2 * m + 1] = static_cast<std::uint32_t>(w >> 32);
  }
}

inline bool InEdgeCell(std::uint32_t bits) {
  return (bits >> kFractionBits) - kEdgeCells >= kCells - 2u * kEdgeCells;
}

// acc[k] = noise · the main table's deviate of bits[k], from <= k < n;
// sets bit k of `edges` (kBlock bits) where bits[k] lies in an edge cell
// (whose entry there is zero, so that the lookup stays in the table).
void MainDeviates(const std::uint32_t* __restrict bits, int from, int n,
                  double noise, const Cell* __restrict main,
                  double* __restrict acc, std::uint64_t* __restrict edges) {
  for (int k = from; k < n; ++k) {
    const std::uint32_t b = bits[k];
    const Cell c = main[b >> kFractionBits];
    acc[k] = noise * static_cast<double>(
                         c.c0 + c.c1 * static_cast<float>(b & kFractionMask));
    edges[k / 64] |= static_cast<std::uint64_t>(InEdgeCell(b)) << (k % 64);
  }
}

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(UTCELL_ASCAN_PORTABLE)
#define UTCELL_SYNTH_AVX2_GATHER 1
// MainDeviates eight samples at a time with AVX2's gathers: the cells
// gathered by index, c1 · r then c0 + that in float, widened and
// multiplied by noise in double: the scalar code's operations, lane by lane
// (no FMA: the avx2 target does not enable it).
__attribute__((target("avx2"))) void MainDeviatesAvx2(
    const std::uint32_t* __restrict bits, int n, double noise,
    const Cell* __restrict main, double* __restrict acc,
    std::uint64_t* __restrict edges) {
  const __m256i fraction_mask = _mm256_set1_epi32(kFractionMask);
  const __m256i first_main = _mm256_set1_epi32(kEdgeCells);
  const __m256i last_main = _mm256_set1_epi32(kCells - kEdgeCells - 1);
  const __m256d vnoise = _mm256_set1_pd(noise);
  const auto* cells = reinterpret_cast<const long long*>(main);
  static_assert(sizeof(Cell) == 8 && offsetof(Cell, c1) == 4);
  int k = 0;
  for (; k + 8 <= n; k += 8) {
    const __m256i b =
        _mm256_loadu_si256(reinterpret_cast<const __m256i*>(bits + k));
    const __m256i i = _mm256_srli_epi32(b, kFractionBits);
    const __m256 r = _mm256_cvtepi32_ps(_mm256_and_si256(b, fraction_mask));
    // The eight cells as two gathers of four (c0, c1) pairs, then c0 and
    // c1 apart: shuffle_ps gives samples 0 1 4 5 | 2 3 6 7, permute4x64
    // puts them in order.
    const __m256 lo = _mm256_castsi256_ps(
        _mm256_i32gather_epi64(cells, _mm256_castsi256_si128(i), 8));
    const __m256 hi = _mm256_castsi256_ps(
        _mm256_i32gather_epi64(cells, _mm256_extracti128_si256(i, 1), 8));
    const __m256 g0 = _mm256_castpd_ps(_mm256_permute4x64_pd(
        _mm256_castps_pd(_mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(2, 0, 2, 0))),
        _MM_SHUFFLE(3, 1, 2, 0)));
    const __m256 g1 = _mm256_castpd_ps(_mm256_permute4x64_pd(
        _mm256_castps_pd(_mm256_shuffle_ps(lo, hi, _MM_SHUFFLE(3, 1, 3, 1))),
        _MM_SHUFFLE(3, 1, 2, 0)));
    const __m256 x = _mm256_add_ps(g0, _mm256_mul_ps(g1, r));
    _mm256_storeu_pd(
        acc + k,
        _mm256_mul_pd(vnoise, _mm256_cvtps_pd(_mm256_castps256_ps128(x))));
    _mm256_storeu_pd(
        acc + k + 4,
        _mm256_mul_pd(vnoise, _mm256_cvtps_pd(_mm256_extractf128_ps(x, 1))));
    const __m256i edge = _mm256_or_si256(_mm256_cmpgt_epi32(first_main, i),
                                         _mm256_cmpgt_epi32(i, last_main));
    const auto lanes = static_cast<std::uint64_t>(
        _mm256_movemask_ps(_mm256_castsi256_ps(edge)));
    edges[k / 64] |= lanes << (k % 64);
  }
  MainDeviates(bits, k, n, noise, main, acc, edges);
}

bool HasAvx2() {
  static const bool has = [] {
    __builtin_cpu_init();
    return __builtin_cpu_supports("avx2") != 0;
  }();
  return has;
}
#endif

// acc[k] = noise · the deviate of sample j0 + k's bits, k < n <= kBlock, for
// the block whose first word is word0: the bits, the deviates of the main
// table for every sample, then the rare samples in an edge cell (1 in 128)
// again through EdgeDeviate.
void NoiseBlock(std::uint64_t word0, int n, double noise, const Cell* main,
                const Cell* edge, double* acc) {
  alignas(32) std::uint32_t bits[kBlock];
  NoiseBits(word0, n, bits);
  std::uint64_t edges[kBlock / 64] = {};
#ifdef UTCELL_SYNTH_AVX2_GATHER
  if (HasAvx2()) {
    MainDeviatesAvx2(bits, n, noise, main, acc, edges);
  } else {
    MainDeviates(bits, 0, n, noise, main, acc, edges);
  }
#else
  MainDeviates(bits, 0, n, noise, main, acc, edges);
#endif
  for (int w = 0; w < kBlock / 64; ++w) {
    for (std::uint64_t m = edges[w]; m != 0; m &= m - 1) {
      const int k = 64 * w + std::countr_zero(m);
      acc[k] = noise * EdgeDeviate(edge, bits[k]);
    }
  }
}

// out[k] += (a0 in0[k] + a1 in1[k]) + (b0 qu0[k] + b1 qu1[k]), k < n.
UTCELL_SYNTH_TARGET_CLONES
void AddPulseRows(const double* __restrict in0, const double* __restrict in1,
                  const double* __restrict qu0, const double* __restrict qu1,
                  double a0, double a1, double b0, double b1, int n,
                  double* __restrict out) {
  for (int k = 0; k < n; ++k) {
    out[k] += (a0 * in0[k] + a1 * in1[k]) + (b0 * qu0[k] + b1 * qu1[k]);
  }
}

// Round half up and clamp to the rails, as floor(x + 1/2) clamped to
// [lo, lo + span], on x − lo + 1/2 >= 0 so that the truncating conversion is
// the floor and the loop vectorises. (That sum rounds at 2^-37 counts, so a
// value within that of a half count may round up instead of down.)
UTCELL_SYNTH_TARGET_CLONES
void RoundBlock(const double* __restrict acc, int n, double lo, double span,
                std::int16_t* __restrict dst) {
  const int bottom = static_cast<int>(lo);
  for (int k = 0; k < n; ++k) {
    const double y = std::min(span, std::max(0.0, acc[k] + (0.5 - lo)));
    dst[k] = static_cast<std::int16_t>(static_cast<int>(y) + bottom);
  }
}

}  // namespace synthesis_detail

double StartDelayForTimeOfFlightUs(double expected_tof_us,
                                   double pre_trigger_us) {
  if (!(pre_trigger_us >= 0.0)) {
    std::ostringstream msg;
    msg << "pre_trigger_us = " << pre_trigger_us << " must be >= 0";
    throw InvalidArgument("pre_trigger_us", msg.str());
  }
  return std::max(0.0, expected_tof_us - pre_trigger_us);
}

std::uint32_t AscanNoiseBits(std::uint64_t seed, std::uint64_t ascan_index,
                             std::uint64_t j) {
  const std::uint64_t w = Mix(Mix(seed ^ Mix(ascan_index)) + j / 2);
  return static_cast<std::uint32_t>(j % 2 == 0 ? w : w >> 32);
}

double StandardNormalFromBits(std::uint32_t bits) {
  const QuantileTables& t = Quantiles();
  return Deviate(t.main.data(), t.edge.data(), bits);
}

struct AscanSynthesizer::Prepared {
  // Samples [begin, end) of the record; sample j reads node row_m + j of the
  // rows at `in0`/`qu0` (phase p) and `in1`/`qu1` (phase p + 1).
  int begin = 0, end = 0;
  std::int64_t row_m = 0;
  const double *in0 = nullptr, *qu0 = nullptr, *in1 = nullptr, *qu1 = nullptr;
  double a0 = 0.0, a1 = 0.0, b0 = 0.0, b1 = 0.0;  // weights of the four rows
};

AscanSynthesizer::AscanSynthesizer(const AscanSettings& settings,
                                   const PulseSpec& pulse)
    : settings_(settings), phases_(TablePhases(settings, pulse)) {
  RequireInRange(settings.gain_db, -20.0, 100.0, "gain_db");
  RequireInRange(settings.start_delay_us, 0.0, 1e6, "start_delay_us");
  RequireInRange(settings.noise_rms_counts, 0.0, 1e4, "noise_rms_counts");
  RequireInRange(settings.reference_fraction, 0.0, 100.0, "reference_fraction");
  if (settings.bits < 8 || settings.bits > 16) {
    std::ostringstream msg;
    msg << "bits = " << settings.bits << " must lie in [8, 16]";
    throw InvalidArgument("bits", msg.str());
  }
  const double samples =
      std::round(settings.record_length_us * settings.sample_rate_mhz);
  if (!(samples >= 1.0 && samples <= 1e6)) {
    std::ostringstream msg;
    msg << "record_length_us = " << settings.record_length_us << " gives "
        << samples << " samples at " << settings.sample_rate_mhz
        << " MHz; a record holds 1 to 1000000 samples";
    throw InvalidArgument("record_length_us", msg.str());
  }
  samples_ = static_cast<int>(samples);
  full_scale_ = (1 << (settings.bits - 1)) - 1;
  scale_ = settings.reference_fraction *
           std::pow(10.0, settings.gain_db / 20.0) * full_scale_;

  // The pulse table: support where the envelope exceeds 1e-5 of its peak (as
  // PulseTemplate), nodes by phase.
  envelope_a_ = EnvelopeCoefficient(pulse);
  step_us_ = 1.0 / (settings.sample_rate_mhz * phases_);
  half_nodes_ = static_cast<int>(
      std::ceil(std::sqrt(-std::log(1e-5) / envelope_a_) / step_us_));
  nodes_ = 2 * half_nodes_ + 1;
  row_length_ = (nodes_ - 1) / phases_ + 2;  // + one zero past the last node
  const std::size_t size = static_cast<std::size_t>(phases_) * row_length_;
  in_phase_.assign(size, 0.0);
  quadrature_.assign(size, 0.0);
  const double w = 2.0 * kPi * pulse.center_frequency_mhz;
  for (int i = 0; i < nodes_; ++i) {
    const double t = (i - half_nodes_) * step_us_;
    const double env = std::exp(-envelope_a_ * t * t);
    const std::size_t at =
        static_cast<std::size_t>(i % phases_) * row_length_ + i / phases_;
    in_phase_[at] = env * std::cos(w * t);
    quadrature_[at] = env * std::sin(w * t);
  }
}

bool AscanSynthesizer::Prepare(const Arrival& a, Prepared* p) const {
  const double magnitude = std::abs(a.amplitude);
  const double scaled = scale_ * magnitude;
  if (!(scaled > kNegligibleCounts) || !std::isfinite(scaled) ||
      !std::isfinite(a.time_us)) {
    return false;
  }
  const double rate = settings_.sample_rate_mhz;
  const double t0 = settings_.start_delay_us;
  // Where the scaled envelope exceeds kNegligibleCounts, within the support.
  const double reach_us =
      std::min(std::sqrt(std::log(scaled / kNegligibleCounts) / envelope_a_),
               half_nodes_ * step_us_);
  const double first = std::ceil((a.time_us - reach_us - t0) * rate);
  const double last = std::floor((a.time_us + reach_us - t0) * rate);
  if (!(last >= 0.0) || !(first < samples_) || first > last) return false;
  // Table coordinate of sample j: u0 + K j (nodes); node i0 and fraction f.
  const double u0 = (t0 - a.time_us) * rate * phases_ + half_nodes_;
  const double i0_real = std::floor(u0);
  const std::int64_t i0 = static_cast<std::int64_t>(i0_real);
  const double f = u0 - i0_real;
  const std::int64_t k = phases_;
  // Samples whose node i0 + K j and its successor lie in the table.
  const std::int64_t j_lo = -FloorDiv(i0, k);
  const std::int64_t j_hi = FloorDiv(nodes_ - 2 - i0, k) + 1;
  p->begin = static_cast<int>(
      std::max<std::int64_t>({0, j_lo, static_cast<std::int64_t>(first)}));
  p->end = static_cast<int>(std::min<std::int64_t>(
      {samples_, j_hi, static_cast<std::int64_t>(last) + 1}));
  if (p->begin >= p->end) return false;
  const std::int64_t phase = i0 - FloorDiv(i0, k) * k;
  p->row_m = FloorDiv(i0, k);
  const std::size_t row0 = static_cast<std::size_t>(phase) * row_length_;
  // Phase p + 1 is the next row, or for p = K − 1 row 0 one node later.
  const std::size_t row1 =
      phase + 1 < k ? row0 + row_length_ : static_cast<std::size_t>(1);
  p->in0 = in_phase_.data() + row0;
  p->qu0 = quadrature_.data() + row0;
  p->in1 = in_phase_.data() + row1;
  p->qu1 = quadrature_.data() + row1;
  const double c = scale_ * a.amplitude.real();
  const double s = scale_ * a.amplitude.imag();
  p->a0 = c * (1.0 - f);
  p->a1 = c * f;
  p->b0 = s * (1.0 - f);
  p->b1 = s * f;
  return true;
}

void AscanSynthesizer::AddPulse(const Prepared& p, int j_begin, int j_end,
                                double* acc) const {
  const int b = std::max(p.begin, j_begin);
  const int e = std::min(p.end, j_end);
  if (b >= e) return;
  const std::int64_t m = p.row_m + b;
  assert(m >= 0 && m + (e - b) < row_length_);
  const double* __restrict in0 = p.in0 + m;
  const double* __restrict in1 = p.in1 + m;
  const double* __restrict qu0 = p.qu0 + m;
  const double* __restrict qu1 = p.qu1 + m;
  double* __restrict out = acc + (b - j_begin);
  synthesis_detail::AddPulseRows(in0, in1, qu0, qu1, p.a0, p.a1, p.b0, p.b1,
                                 e - b, out);
}

AscanInfo AscanSynthesizer::Synthesize(std::span<const Arrival> arrivals,
                                       std::uint64_t ascan_index,
                                       std::span<std::int16_t> out) const {
  if (out.size() != static_cast<std::size_t>(samples_)) {
    std::ostringstream msg;
    msg << "out holds " << out.size() << " samples; the record has "
        << samples_;
    throw InvalidArgument("out", msg.str());
  }
  const double noise = settings_.noise_rms_counts;
  const QuantileTables& tables = Quantiles();
  const Cell* main = tables.main.data();
  const Cell* edge = tables.edge.data();
  const std::uint64_t key = Mix(settings_.seed ^ Mix(ascan_index));
  const double hi = full_scale_;
  const double lo = -full_scale_ - 1.0;

  // The arrivals' constants once per record (for more than kMaxPrepared,
  // once per block instead).
  std::array<Prepared, kMaxPrepared> prepared;
  std::size_t count = 0;
  const bool per_block = arrivals.size() > kMaxPrepared;
  if (!per_block) {
    for (const Arrival& a : arrivals) {
      if (Prepare(a, &prepared[count])) ++count;
    }
  }

  // Block by block in a stack workspace: noise, pulses, then rounding. Two
  // samples take the halves of one 64-bit word of the counter-based
  // generator: word m = Mix(key + m) gives samples 2m (low half) and 2m + 1.
  alignas(32) double acc[kBlock];
  for (int j0 = 0; j0 < samples_; j0 += kBlock) {
    const int n = std::min(kBlock, samples_ - j0);
    if (noise == 0.0) {
      std::fill_n(acc, n, 0.0);
    } else {
      synthesis_detail::NoiseBlock(key + static_cast<std::uint64_t>(j0 / 2), n,
                                   noise, main, edge, acc);
    }
    if (per_block) {
      Prepared p;
      for (const Arrival& a : arrivals) {
        if (Prepare(a, &p)) AddPulse(p, j0, j0 + n, acc);
      }
    } else {
      for (std::size_t i = 0; i < count; ++i) {
        AddPulse(prepared[i], j0, j0 + n, acc);
      }
    }
    synthesis_detail::RoundBlock(acc, n, lo, hi - lo, out.data() + j0);
  }

  // Saturation is judged on the final samples: a sample at a rail is saturated.
  AscanInfo info;
  info.samples = samples_;
  const std::int16_t top = static_cast<std::int16_t>(full_scale_);
  const std::int16_t bottom = static_cast<std::int16_t>(-full_scale_ - 1);
  std::int16_t mn = out[0], mx = out[0];
  int rails = 0;
  for (const std::int16_t v : out) {
    mn = std::min(mn, v);
    mx = std::max(mx, v);
    rails += (v == top) + (v == bottom);
  }
  info.min_count = mn;
  info.max_count = mx;
  info.saturated_samples = rails;
  info.saturated = rails > 0;
  return info;
}

}  // namespace utcell::ultrasound
