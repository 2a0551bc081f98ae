#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "engine/imaging/plot.h"

namespace utcell::imaging {

/// What a C-scan cell holds: the gated peak amplitude in dB relative to a
/// reference amplitude, the same in % of full-screen height, or the time of
/// flight of the gated peak.
enum class Quantity { kAmplitudeDb, kAmplitudePercentFsh, kTimeOfFlightUs };

/// API names: "amplitude" (both amplitude quantities) or "tof".
const char* QuantityName(Quantity q);
/// "dB", "% FSH", "us": the unit as the API's JSON and CSV give it (ASCII).
const char* QuantityUnit(Quantity q);
/// The unit as a picture labels it: "dB", "% FSH", "µs" (UTF-8).
const char* QuantityUnitLabel(Quantity q);

/// The placement of a C-scan grid on the scanned surface's (u, v) chart, mm.
/// Cell (c, r) is centred at (u0_mm + c · pitch_u_mm, v0_mm + r · pitch_v_mm)
/// and covers ± half a pitch around it, so raster points taken at the scan
/// pitches from (u0, v0) fall on cell centres.
struct GridSpec {
  double u0_mm = 0.0;
  double v0_mm = 0.0;
  double pitch_u_mm = 1.0;
  double pitch_v_mm = 1.0;
  int width = 0;   ///< cells along u (columns)
  int height = 0;  ///< cells along v (rows)
};

/// Largest grid accepted (cells), ~ 400 MB of doubles.
inline constexpr std::int64_t kMaxGridCells = 50'000'000;

/// Throws InvalidArgument("u0_mm"/"v0_mm" non-finite, "pitch_u_mm"/
/// "pitch_v_mm" not finite and > 0, "width"/"height" < 1, "width" when
/// width · height > kMaxGridCells).
void ValidateGridSpec(const GridSpec& spec);

/// A C-scan: row-major values, values[r · width + c] at cell (c, r) of `grid`
/// (rows = v), NaN where no sample fell. The JSON/CSV form of API.md's
/// cscan.json.
struct Cscan {
  Quantity quantity = Quantity::kAmplitudeDb;
  GridSpec grid;
  std::vector<double> values;

  double at(int c, int r) const {
    return values[static_cast<std::size_t>(r) * grid.width + c];
  }
  double u_mm(int c) const { return grid.u0_mm + c * grid.pitch_u_mm; }
  double v_mm(int r) const { return grid.v0_mm + r * grid.pitch_v_mm; }
};

/// One gated A-scan placed on the surface: its (u, v) in mm and the value of
/// the quantity.
struct CscanSample {
  double u_mm = 0.0;
  double v_mm = 0.0;
  double value = 0.0;
};

/// The grid that covers the samples at the given pitches, aligned to the
/// lattice they were taken on: the cell centres' phase is the circular mean
/// of u (and v) modulo the pitch, so jittered raster points still fall one per
/// cell; (u0, v0) is the lattice point nearest the smallest u and v, and
/// width/height reach the largest. Non-finite samples are skipped. When
/// v_period_mm > 0 (a closed surface such as a tube, v wrapping with that
/// period) and the samples' v span reaches all the way around, the grid covers
/// one full period, height = round(period / pitch_v_mm), and pitch_v_mm is
/// adjusted so that height · pitch_v_mm equals the period exactly. Throws
/// InvalidArgument("samples") when no finite sample exists,
/// ("pitch_u_mm"/"pitch_v_mm"/"v_period_mm") for non-positive or non-finite
/// pitches or a negative period, and as ValidateGridSpec for a too large
/// grid.
GridSpec DeriveGridSpec(std::span<const CscanSample> samples, double pitch_u_mm,
                        double pitch_v_mm, double v_period_mm = 0.0);

/// DeriveGridSpec one sample at a time, for samples that are never all in
/// memory at once (a scan's positions read chunk by chunk): Add every
/// position in the samples' order, then Build. DeriveGridSpec(samples) is
/// Add of each sample's (u, v), then Build. The lattice phase is the circular
/// mean relative to the first finite sample, which only rounding tells apart
/// from relative to the smallest one. O(1) memory. Not thread-safe.
class GridSpecBuilder {
 public:
  /// Throws as DeriveGridSpec for bad pitches or period.
  GridSpecBuilder(double pitch_u_mm, double pitch_v_mm,
                  double v_period_mm = 0.0);
  /// Non-finite positions are skipped. Never throws.
  void Add(double u_mm, double v_mm);
  /// Positions added that were finite.
  std::size_t count() const { return count_; }
  /// Throws as DeriveGridSpec (no finite sample, too large a grid).
  GridSpec Build() const;

 private:
  double pitch_u_ = 1.0, pitch_v_ = 1.0, period_ = 0.0;
  double ku_ = 0.0, kv_ = 0.0;
  double u_ref_ = 0.0, v_ref_ = 0.0;
  double u_lo_, u_hi_, v_lo_, v_hi_;
  double su_ = 0.0, cu_ = 0.0, sv_ = 0.0, cv_ = 0.0;
  std::size_t count_ = 0;
};

/// How several samples landing in one cell combine.
///  kMean (the default): the arithmetic mean. At the scan pitch a cell
///   usually gets one sample; several arrive at line turn-arounds, from
///   position jitter or re-scanned strips. The mean keeps the value unbiased
///   for a smooth field and averages noise down. kMax would favour the
///   strongest echo, which in through-transmission (defect = loss of signal)
///   hides small defects, so it is offered only for pulse-echo-like data.
///  kMax: the largest value.
enum class CellCombine { kMean, kMax };

struct GriddingOptions {
  CellCombine combine = CellCombine::kMean;
  /// > 0: v wraps with this period (the grid should then span one period, see
  /// DeriveGridSpec); samples are wrapped into the grid's v range.
  double v_period_mm = 0.0;
};

/// Grids scattered samples: each sample goes to the cell whose centre is
/// nearest (round((u − u0)/pitch_u), same for v); samples outside the grid and
/// non-finite ones are dropped and counted. Cells without a sample are NaN,
/// never 0. Throws as ValidateGridSpec and InvalidArgument("v_period_mm") for a
/// negative or non-finite period. Allocates the grid and one count per cell.
struct GriddingStats {
  std::size_t placed = 0;
  std::size_t dropped = 0;  ///< outside the grid or non-finite
  std::size_t empty_cells = 0;
};
Cscan GridSamples(std::span<const CscanSample> samples, const GridSpec& grid,
                  Quantity quantity, const GriddingOptions& options = {},
                  GriddingStats* stats = nullptr);

/// GridSamples one sample at a time: Add every sample in order, then Build;
/// the same cells as GridSamples of those samples in that order, bit for bit.
/// Holds the grid and one count per cell (12 bytes a cell), nothing per
/// sample. Not thread-safe.
class CscanBuilder {
 public:
  /// Throws as GridSamples for a bad grid or period.
  CscanBuilder(const GridSpec& grid, Quantity quantity,
               const GriddingOptions& options = {});
  /// Places one sample (dropped and counted when non-finite or outside the
  /// grid). Never throws.
  void Add(double u_mm, double v_mm, double value);
  const GriddingStats& stats() const { return stats_; }
  /// The C-scan of the samples added; the builder is left empty. Never
  /// throws but bad_alloc.
  Cscan Build();

 private:
  Cscan out_;
  std::vector<std::uint32_t> counts_;
  GriddingStats stats_;
  double inv_pu_ = 1.0, inv_pv_ = 1.0, period_ = 0.0;
  bool max_ = false;
};

/// Median of the finite values (NaN when none). Copies the finite values.
double FiniteMedian(std::span<const double> values);

/// The grid as CSV: a comment header "# quantity=...,unit=...,u0_mm=...,
/// v0_mm=...,pitch_u_mm=...,pitch_v_mm=...,width=...,height=...", then a
/// header row "v_mm\u_mm,<u of each column>", then one row per v (ascending,
/// as in cscan.json) starting with its v; NaN cells are empty fields. Numbers
/// with up to 6 significant decimals (%.6g).
std::string CscanCsv(const Cscan& cscan);
/// Receives a text piece by piece, in order.
using TextSink = std::function<void(std::string_view piece)>;
/// CscanCsv's text in pieces of `piece_bytes` to piece_bytes plus a row,
/// never whole, for a store that takes a blob in pieces. Throws as CscanCsv
/// and what the sink throws.
void WriteCscanCsv(const Cscan& cscan, const TextSink& sink,
                   std::size_t piece_bytes = std::size_t{1} << 20);

/// Rendering choices for RenderCscan.
struct CscanRenderOptions {
  Palette palette = Palette::kPaper;
  /// Amplitude in dB: the colour range is [top − db_range, top], top =
  /// value_max if given, else the largest finite value.
  double db_range = 20.0;
  /// Override the colour range ends (for % FSH the default is 0–100, for tof
  /// the finite data's range).
  std::optional<double> value_min;
  std::optional<double> value_max;
  std::string job;  ///< goes into the title, e.g. the job id
  int data_width_px = 800;
};

/// The colour range RenderCscan uses (min, max) for these options. Throws
/// InvalidArgument("db_range") unless db_range > 0 and finite,
/// ("value_max") when the range is empty (max <= min).
std::pair<double, double> CscanColorRange(const Cscan& cscan,
                                          const CscanRenderOptions& options);

/// The C-scan as a picture via plot.h: u along x, v along y (both in mm, cell
/// edges at the plot's borders), colour bar labelled with the unit, title
/// "<job>: <quantity> (<unit>)" plus the dB range for dB. Throws as
/// CscanColorRange and RenderHeatMap.
cv::Mat RenderCscan(const Cscan& cscan, const CscanRenderOptions& options = {});

/// RenderCscan encoded as PNG.
std::vector<std::uint8_t> CscanPng(const Cscan& cscan,
                                   const CscanRenderOptions& options = {});

}  // namespace utcell::imaging
