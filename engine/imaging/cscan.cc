#include "engine/imaging/cscan.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <sstream>
#include <system_error>

#include "engine/core/errors.h"
#include "engine/core/require.h"
#include "engine/imaging/png.h"

namespace utcell::imaging {
namespace {

constexpr double kPi = std::numbers::pi;

// %.6g: std::to_chars with a precision prints as printf does in the "C"
// locale, the same bytes without printf's format parsing.
void AppendNumber(std::string& out, double v) {
  if (!std::isfinite(v)) return;  // empty field = no data
  char buf[32];
  const auto [end, error] =
      std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
  out.append(buf, error == std::errc{} ? end : buf);
}

}  // namespace

const char* QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kAmplitudeDb:
    case Quantity::kAmplitudePercentFsh:
      return "amplitude";
    case Quantity::kTimeOfFlightUs:
      return "tof";
  }
  return "amplitude";
}

const char* QuantityUnit(Quantity q) {
  switch (q) {
    case Quantity::kAmplitudeDb:
      return "dB";
    case Quantity::kAmplitudePercentFsh:
      return "% FSH";
    case Quantity::kTimeOfFlightUs:
      return "us";
  }
  return "dB";
}

const char* QuantityUnitLabel(Quantity q) {
  return q == Quantity::kTimeOfFlightUs ? "\u00b5s" : QuantityUnit(q);
}

void ValidateGridSpec(const GridSpec& spec) {
  if (!std::isfinite(spec.u0_mm)) {
    throw InvalidArgument("u0_mm", "u0_mm must be finite");
  }
  if (!std::isfinite(spec.v0_mm)) {
    throw InvalidArgument("v0_mm", "v0_mm must be finite");
  }
  RequirePositive(spec.pitch_u_mm, "pitch_u_mm",
                  " must be a finite length > 0 mm");
  RequirePositive(spec.pitch_v_mm, "pitch_v_mm",
                  " must be a finite length > 0 mm");
  if (spec.width < 1) {
    throw InvalidArgument("width", "width = " + std::to_string(spec.width) +
                                       " must be >= 1 cell");
  }
  if (spec.height < 1) {
    throw InvalidArgument("height", "height = " + std::to_string(spec.height) +
                                        " must be >= 1 cell");
  }
  const std::int64_t cells = static_cast<std::int64_t>(spec.width) *
                             static_cast<std::int64_t>(spec.height);
  if (cells > kMaxGridCells) {
    throw InvalidArgument(
        "width", "the grid of " + std::to_string(spec.width) + " x " +
                     std::to_string(spec.height) + " cells exceeds " +
                     std::to_string(kMaxGridCells) +
                     " cells; use a coarser pitch or a smaller region");
  }
}

GridSpecBuilder::GridSpecBuilder(double pitch_u_mm, double pitch_v_mm,
                                 double v_period_mm)
    : pitch_u_(pitch_u_mm),
      pitch_v_(pitch_v_mm),
      period_(v_period_mm),
      u_lo_(std::numeric_limits<double>::infinity()),
      u_hi_(-u_lo_),
      v_lo_(u_lo_),
      v_hi_(-u_lo_) {
  RequirePositive(pitch_u_mm, "pitch_u_mm", " must be a finite length > 0 mm");
  RequirePositive(pitch_v_mm, "pitch_v_mm", " must be a finite length > 0 mm");
  RequireNonNegative(v_period_mm, "v_period_mm",
                     " must be finite and >= 0 (0: v does not wrap)");
  ku_ = 2.0 * kPi / pitch_u_mm;
  kv_ = 2.0 * kPi / pitch_v_mm;
}

void GridSpecBuilder::Add(double u_mm, double v_mm) {
  if (!std::isfinite(u_mm) || !std::isfinite(v_mm)) return;
  if (count_ == 0) {
    u_ref_ = u_mm;
    v_ref_ = v_mm;
  }
  ++count_;
  u_lo_ = std::min(u_lo_, u_mm);
  u_hi_ = std::max(u_hi_, u_mm);
  v_lo_ = std::min(v_lo_, v_mm);
  v_hi_ = std::max(v_hi_, v_mm);
  // The lattice the raster points sit on: the circular mean of u (v) modulo
  // the pitch. Jittered positions scatter around it, so the extreme sample
  // (the smallest u) is not a lattice point; aligning the cells to the
  // lattice keeps one raster point per cell centre. The angles are taken
  // from the first sample, so that they stay small on a long scan.
  su_ += std::sin(ku_ * (u_mm - u_ref_));
  cu_ += std::cos(ku_ * (u_mm - u_ref_));
  sv_ += std::sin(kv_ * (v_mm - v_ref_));
  cv_ += std::cos(kv_ * (v_mm - v_ref_));
}

GridSpec GridSpecBuilder::Build() const {
  if (count_ == 0) {
    throw InvalidArgument("samples",
                          "no sample has a finite (u, v); nothing to grid");
  }
  // Cell counts, guarded before the conversion to int.
  auto cells = [](const char* field, double span, double pitch) {
    const double n = std::floor(span / pitch + 0.5) + 1.0;
    if (!(n <= static_cast<double>(kMaxGridCells))) {
      throw InvalidArgument(field, "the samples span " + FormatNumber(span) +
                                       " mm, too many cells at this pitch");
    }
    return static_cast<int>(n);
  };
  // The lattice point nearest the smallest coordinate.
  auto origin = [](double ref, double lo, double s, double c, double k,
                   double pitch) {
    const double phase = (s == 0.0 && c == 0.0) ? 0.0 : std::atan2(s, c) / k;
    const double o = ref + phase;
    return o + pitch * std::floor((lo - o) / pitch + 0.5);
  };
  GridSpec g;
  g.u0_mm = origin(u_ref_, u_lo_, su_, cu_, ku_, pitch_u_);
  g.v0_mm = origin(v_ref_, v_lo_, sv_, cv_, kv_, pitch_v_);
  g.pitch_u_mm = pitch_u_;
  g.pitch_v_mm = pitch_v_;
  g.width = cells("width", u_hi_ - g.u0_mm, pitch_u_);
  g.height = cells("height", v_hi_ - g.v0_mm, pitch_v_);
  if (period_ > 0.0 && (v_hi_ - v_lo_) + 1.5 * pitch_v_ >= period_) {
    // All the way round: one period, pitch adjusted so the cells tile it.
    g.height = std::max(1, static_cast<int>(std::lround(period_ / pitch_v_)));
    g.pitch_v_mm = period_ / g.height;
  }
  ValidateGridSpec(g);
  return g;
}

GridSpec DeriveGridSpec(std::span<const CscanSample> samples, double pitch_u_mm,
                        double pitch_v_mm, double v_period_mm) {
  GridSpecBuilder builder(pitch_u_mm, pitch_v_mm, v_period_mm);
  for (const CscanSample& s : samples) builder.Add(s.u_mm, s.v_mm);
  return builder.Build();
}

CscanBuilder::CscanBuilder(const GridSpec& grid, Quantity quantity,
                           const GriddingOptions& options) {
  ValidateGridSpec(grid);
  RequireNonNegative(options.v_period_mm, "v_period_mm",
                     " must be finite and >= 0 (0: v does not wrap)");
  out_.quantity = quantity;
  out_.grid = grid;
  const std::size_t cells = static_cast<std::size_t>(grid.width) * grid.height;
  out_.values.assign(cells, 0.0);
  counts_.assign(cells, 0);
  inv_pu_ = 1.0 / grid.pitch_u_mm;
  inv_pv_ = 1.0 / grid.pitch_v_mm;
  period_ = options.v_period_mm;
  max_ = options.combine == CellCombine::kMax;
}

void CscanBuilder::Add(double u_mm, double v_mm, double value) {
  if (!std::isfinite(u_mm) || !std::isfinite(v_mm) || !std::isfinite(value)) {
    ++stats_.dropped;
    return;
  }
  const GridSpec& grid = out_.grid;
  const double cu = std::floor((u_mm - grid.u0_mm) * inv_pu_ + 0.5);
  double dv = v_mm - grid.v0_mm;
  if (period_ > 0.0) {
    // Into [−pitch/2, period − pitch/2): the seam cell keeps both sides.
    dv -= period_ * std::floor((dv + 0.5 * grid.pitch_v_mm) / period_);
  }
  const double cv = std::floor(dv * inv_pv_ + 0.5);
  if (!(cu >= 0.0 && cu < grid.width && cv >= 0.0 && cv < grid.height)) {
    ++stats_.dropped;
    return;
  }
  const std::size_t k =
      static_cast<std::size_t>(cv) * grid.width + static_cast<std::size_t>(cu);
  double& cell = out_.values[k];
  if (counts_[k] == 0) {
    cell = value;
  } else if (max_) {
    cell = std::max(cell, value);
  } else {
    cell += value;
  }
  ++counts_[k];
  ++stats_.placed;
}

Cscan CscanBuilder::Build() {
  for (std::size_t k = 0; k < counts_.size(); ++k) {
    if (counts_[k] == 0) {
      out_.values[k] = std::numeric_limits<double>::quiet_NaN();
      ++stats_.empty_cells;
    } else if (!max_ && counts_[k] > 1) {
      out_.values[k] /= counts_[k];
    }
  }
  std::vector<std::uint32_t>().swap(counts_);
  Cscan out = std::move(out_);
  out_ = Cscan{};
  return out;
}

Cscan GridSamples(std::span<const CscanSample> samples, const GridSpec& grid,
                  Quantity quantity, const GriddingOptions& options,
                  GriddingStats* stats) {
  CscanBuilder builder(grid, quantity, options);
  for (const CscanSample& s : samples) builder.Add(s.u_mm, s.v_mm, s.value);
  Cscan out = builder.Build();
  if (stats != nullptr) *stats = builder.stats();
  return out;
}

double FiniteMedian(std::span<const double> values) {
  std::vector<double> finite;
  finite.reserve(values.size());
  for (double v : values) {
    if (std::isfinite(v)) finite.push_back(v);
  }
  if (finite.empty()) return std::numeric_limits<double>::quiet_NaN();
  const std::size_t mid = finite.size() / 2;
  std::nth_element(finite.begin(), finite.begin() + mid, finite.end());
  double m = finite[mid];
  if (finite.size() % 2 == 0) {
    m = 0.5 * (m + *std::max_element(finite.begin(), finite.begin() + mid));
  }
  return m;
}

namespace {

void CheckCsvGrid(const Cscan& cscan) {
  const GridSpec& g = cscan.grid;
  ValidateGridSpec(g);
  if (cscan.values.size() != static_cast<std::size_t>(g.width) * g.height) {
    throw InvalidArgument(
        "values", "the C-scan holds " + std::to_string(cscan.values.size()) +
                      " values for a grid of " + std::to_string(g.width) +
                      " x " + std::to_string(g.height));
  }
}

// CscanCsv's text a line at a time (the header lines, then a line per row):
// `line` receives each, in order, in `buffer`.
template <typename F>
void ForEachCsvLine(const Cscan& cscan, std::string& buffer, F&& line) {
  CheckCsvGrid(cscan);
  const GridSpec& g = cscan.grid;
  char head[512];
  const int n = std::snprintf(
      head, sizeof head,
      "# quantity=%s,unit=%s,u0_mm=%.9g,v0_mm=%.9g,pitch_u_mm=%.9g,"
      "pitch_v_mm=%.9g,width=%d,height=%d\n",
      QuantityName(cscan.quantity), QuantityUnit(cscan.quantity), g.u0_mm,
      g.v0_mm, g.pitch_u_mm, g.pitch_v_mm, g.width, g.height);
  buffer.assign(head, static_cast<std::size_t>(n));
  line(buffer);
  buffer = "v_mm\\u_mm";
  for (int c = 0; c < g.width; ++c) {
    buffer += ',';
    AppendNumber(buffer, cscan.u_mm(c));
  }
  buffer += '\n';
  line(buffer);
  for (int r = 0; r < g.height; ++r) {
    buffer.clear();
    AppendNumber(buffer, cscan.v_mm(r));
    for (int c = 0; c < g.width; ++c) {
      buffer += ',';
      AppendNumber(buffer, cscan.at(c, r));
    }
    buffer += '\n';
    line(buffer);
  }
}

}  // namespace

std::string CscanCsv(const Cscan& cscan) {
  CheckCsvGrid(cscan);  // before the grid's size is trusted
  std::string out, line;
  out.reserve(static_cast<std::size_t>(cscan.grid.width + 1) *
                  (cscan.grid.height + 1) * 8 +
              256);
  ForEachCsvLine(cscan, line, [&](const std::string& l) { out += l; });
  return out;
}

void WriteCscanCsv(const Cscan& cscan, const TextSink& sink,
                   std::size_t piece_bytes) {
  std::string line, piece;
  piece.reserve(piece_bytes + 4096);
  ForEachCsvLine(cscan, line, [&](const std::string& l) {
    piece += l;
    if (piece.size() >= piece_bytes) {
      sink(piece);
      piece.clear();
    }
  });
  if (!piece.empty()) sink(piece);
}

std::pair<double, double> CscanColorRange(const Cscan& cscan,
                                          const CscanRenderOptions& options) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (double v : cscan.values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  if (!(hi >= lo)) {  // no data at all: any non-empty range
    lo = 0.0;
    hi = 1.0;
  }
  double a = 0.0, b = 1.0;
  switch (cscan.quantity) {
    case Quantity::kAmplitudeDb:
      if (!(std::isfinite(options.db_range) && options.db_range > 0.0)) {
        std::ostringstream msg;
        msg << "db_range = " << options.db_range << " must be > 0 dB";
        throw InvalidArgument("db_range", msg.str());
      }
      b = options.value_max.value_or(hi);
      a = options.value_min.value_or(b - options.db_range);
      break;
    case Quantity::kAmplitudePercentFsh:
      a = options.value_min.value_or(0.0);
      b = options.value_max.value_or(100.0);
      break;
    case Quantity::kTimeOfFlightUs:
      a = options.value_min.value_or(lo);
      b = options.value_max.value_or(hi > lo ? hi : lo + 1.0);
      break;
  }
  if (!(std::isfinite(a) && std::isfinite(b) && b > a)) {
    std::ostringstream msg;
    msg << "the colour range [" << a << ", " << b
        << "] is empty; give value_max > value_min";
    throw InvalidArgument("value_max", msg.str());
  }
  return {a, b};
}

cv::Mat RenderCscan(const Cscan& cscan, const CscanRenderOptions& options) {
  const GridSpec& g = cscan.grid;
  ValidateGridSpec(g);
  const auto [lo, hi] = CscanColorRange(cscan, options);
  HeatMap map;
  map.rows = g.height;
  map.cols = g.width;
  map.values = cscan.values;
  map.x_min_mm = g.u0_mm - 0.5 * g.pitch_u_mm;
  map.x_max_mm = map.x_min_mm + g.width * g.pitch_u_mm;
  map.y_min_mm = g.v0_mm - 0.5 * g.pitch_v_mm;
  map.y_max_mm = map.y_min_mm + g.height * g.pitch_v_mm;
  map.palette = options.palette;
  map.value_min = lo;
  map.value_max = hi;
  std::ostringstream title;
  if (!options.job.empty()) title << options.job << ": ";
  title << QuantityName(cscan.quantity) << " ("
        << QuantityUnitLabel(cscan.quantity) << ")";
  if (cscan.quantity == Quantity::kAmplitudeDb) {
    title << ", range " << (hi - lo) << " dB";
  }
  map.title = title.str();
  map.unit_label = QuantityUnitLabel(cscan.quantity);
  map.x_label = "u (mm)";
  map.y_label = "v (mm)";
  map.data_width_px = options.data_width_px;
  return RenderHeatMap(map);
}

std::vector<std::uint8_t> CscanPng(const Cscan& cscan,
                                   const CscanRenderOptions& options) {
  return EncodePng(RenderCscan(cscan, options));
}

}  // namespace utcell::imaging
