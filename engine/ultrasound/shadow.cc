#include "engine/ultrasound/shadow.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"

namespace utcell::ultrasound {
namespace {

using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;
constexpr int kMaxCellsPerSide = 4096;

}  // namespace

void ValidateBeamDefect(const BeamDefect& defect) {
  if (!(defect.z_mm >= 0.0) || !std::isfinite(defect.z_mm)) {
    std::ostringstream msg;
    msg << "z_mm = " << defect.z_mm
        << " must be a finite distance >= 0 from the transmitter face";
    throw InvalidArgument("z_mm", msg.str());
  }
  if (!(defect.transmission >= 0.0 && defect.transmission <= 1.0)) {
    std::ostringstream msg;
    msg << "transmission = " << defect.transmission
        << " must lie in [0, 1] (0 = fully blocking air gap)";
    throw InvalidArgument("transmission", msg.str());
  }
  if (defect.shape == BeamDefect::Shape::kDisc) {
    if (!(defect.diameter_mm > 0.0) || !std::isfinite(defect.diameter_mm) ||
        !std::isfinite(defect.center_x_mm) ||
        !std::isfinite(defect.center_y_mm)) {
      std::ostringstream msg;
      msg << "disc diameter_mm = " << defect.diameter_mm
          << " must be > 0 with a finite centre";
      throw InvalidArgument("diameter_mm", msg.str());
    }
    return;
  }
  const std::size_t count = defect.vertices_xy_mm.size();
  if (count % 2 != 0 || count < 6 || count > 2 * kMaxPolygonVertices) {
    std::ostringstream msg;
    msg << "vertices_xy_mm holds " << count
        << " coordinates; a polygon needs x,y pairs for 3 to "
        << kMaxPolygonVertices << " vertices";
    throw InvalidArgument("vertices_xy_mm", msg.str());
  }
  for (double v : defect.vertices_xy_mm) {
    if (!std::isfinite(v)) {
      throw InvalidArgument("vertices_xy_mm",
                            "polygon coordinates must be finite");
    }
  }
}

std::complex<double> ProductIntegral(const BeamPlane& p1, const BeamPlane& p2) {
  cd sum = 0.0;
  for (int n = 0; n < p1.terms; ++n) {
    for (int m = 0; m < p2.terms; ++m) {
      sum += p1.c[n] * p2.c[m] * kPi / -(p1.d[n] + p2.d[m]);
    }
  }
  return sum *
         std::polar(p1.amplitude * p2.amplitude, p1.phase_rad + p2.phase_rad);
}

ShadowKernel::ShadowKernel(const MgbBeam& tx, const BeamPlane& tx_plane,
                           const BeamPlane& rx_plane, double z_mm,
                           const ShadowKernelOptions& options)
    : z_mm_(z_mm) {
  cell_mm_ = options.cell_mm > 0.0 ? options.cell_mm : tx.wavelength_mm() / 8.0;
  if (!(options.cell_mm >= 0.0) || !std::isfinite(options.cell_mm)) {
    std::ostringstream msg;
    msg << "cell_mm = " << options.cell_mm << " must be >= 0 (0 = lambda/8)";
    throw InvalidArgument("cell_mm", msg.str());
  }
  total_ = ProductIntegral(tx_plane, rx_plane);
  // Start from the aperture plus the far-field spread, grow until the grid
  // holds the whole weight.
  double half_width = 1.5 * tx.radius_mm() + tx_plane.z_equivalent_mm *
                                                 tx.wavelength_mm() /
                                                 tx.probe().element_diameter_mm;
  std::vector<double> xs;
  std::vector<cd> scratch, grid_tx, grid_rx;
  for (;;) {
    n_ = static_cast<int>(std::ceil(2.0 * half_width / cell_mm_));
    if (n_ > kMaxCellsPerSide) {
      std::ostringstream msg;
      msg << "cell_mm = " << cell_mm_ << " needs " << n_
          << " cells per side (max " << kMaxCellsPerSide
          << "); use a coarser cell";
      throw InvalidArgument("cell_mm", msg.str());
    }
    half_width_mm_ = 0.5 * n_ * cell_mm_;
    const std::size_t n = static_cast<std::size_t>(n_);
    xs.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      xs[i] = -half_width_mm_ + (static_cast<double>(i) + 0.5) * cell_mm_;
    }
    scratch.resize(static_cast<std::size_t>(kMaxMgbTerms) * 2 * n);
    grid_tx.resize(n * n);
    grid_rx.resize(n * n);
    MgbBeam::EvaluateGrid(tx_plane, xs, xs, scratch, grid_tx);
    MgbBeam::EvaluateGrid(rx_plane, xs, xs, scratch, grid_rx);
    prefix_.assign((n + 1) * n, 0.0);
    grid_total_ = 0.0;
    const double area = cell_mm_ * cell_mm_;
    for (std::size_t j = 0; j < n; ++j) {
      cd* row = prefix_.data() + j * (n + 1);
      for (std::size_t i = 0; i < n; ++i) {
        row[i + 1] = row[i] + grid_tx[j * n + i] * grid_rx[j * n + i] * area;
      }
      grid_total_ += row[n];
    }
    if (std::abs(grid_total_ - total_) <=
        options.truncation_tolerance * std::abs(total_)) {
      break;
    }
    if (half_width_mm_ >= options.max_half_width_mm) {
      std::ostringstream msg;
      msg << "the beam weight at z = " << z_mm
          << " mm does not fit in a grid of half "
          << "width " << options.max_half_width_mm
          << " mm (grid/exact = " << std::abs(grid_total_ / total_)
          << "); raise max_half_width_mm or use a "
          << "finer cell_mm";
      throw Infeasible("max_half_width_mm", msg.str());
    }
    half_width = std::min(1.3 * half_width_mm_, options.max_half_width_mm);
  }
}

std::complex<double> ShadowKernel::BlockedWeight(
    const BeamDefect& defect) const {
  if (n_ == 0) return 0.0;
  const std::size_t stride = static_cast<std::size_t>(n_) + 1;
  const double inv_h = 1.0 / cell_mm_;
  // Cumulative weight of row j from the grid's left edge to x (linear within a
  // cell).
  auto cumulative = [&](std::size_t j, double x) {
    const cd* row = prefix_.data() + j * stride;
    const double t =
        std::clamp((x + half_width_mm_) * inv_h, 0.0, static_cast<double>(n_));
    const int i = std::min(static_cast<int>(t), n_ - 1);
    const double frac = t - i;
    return row[i] + frac * (row[i + 1] - row[i]);
  };
  double y_min, y_max;
  const bool disc = defect.shape == BeamDefect::Shape::kDisc;
  const double r = 0.5 * defect.diameter_mm;
  if (disc) {
    y_min = defect.center_y_mm - r;
    y_max = defect.center_y_mm + r;
  } else {
    y_min = y_max = defect.vertices_xy_mm[1];
    for (std::size_t k = 1; k < defect.vertices_xy_mm.size(); k += 2) {
      y_min = std::min(y_min, defect.vertices_xy_mm[k]);
      y_max = std::max(y_max, defect.vertices_xy_mm[k]);
    }
  }
  // Rows whose centre y_j = −W + (j + ½) h lies in [y_min, y_max].
  const int j0 = std::max(
      0, static_cast<int>(std::ceil((y_min + half_width_mm_) * inv_h - 0.5)));
  const int j1 = std::min(
      n_ - 1,
      static_cast<int>(std::floor((y_max + half_width_mm_) * inv_h - 0.5)));
  cd blocked = 0.0;
  std::array<double, kMaxPolygonVertices> crossings;
  const std::size_t vertex_count = defect.vertices_xy_mm.size() / 2;
  for (int j = j0; j <= j1; ++j) {
    const double y = -half_width_mm_ + (j + 0.5) * cell_mm_;
    const std::size_t row = static_cast<std::size_t>(j);
    if (disc) {
      const double dy = y - defect.center_y_mm;
      const double s2 = r * r - dy * dy;
      if (s2 <= 0.0) continue;
      const double s = std::sqrt(s2);
      blocked += cumulative(row, defect.center_x_mm + s) -
                 cumulative(row, defect.center_x_mm - s);
      continue;
    }
    // Even-odd scanline: crossings of the row's line with the polygon's edges.
    std::size_t count = 0;
    const double* v = defect.vertices_xy_mm.data();
    for (std::size_t k = 0; k < vertex_count; ++k) {
      const std::size_t l = (k + 1) % vertex_count;
      const double ya = v[2 * k + 1], yb = v[2 * l + 1];
      if ((ya <= y) != (yb <= y)) {
        const double xa = v[2 * k], xb = v[2 * l];
        crossings[count++] = xa + (y - ya) * (xb - xa) / (yb - ya);
      }
    }
    std::sort(crossings.begin(), crossings.begin() + count);
    for (std::size_t k = 0; k + 1 < count; k += 2) {
      blocked +=
          cumulative(row, crossings[k + 1]) - cumulative(row, crossings[k]);
    }
  }
  return blocked;
}

std::complex<double> ShadowKernel::ShadowFactor(
    const BeamDefect& defect) const {
  double cx, cy, radius;
  if (defect.shape == BeamDefect::Shape::kDisc) {
    cx = defect.center_x_mm;
    cy = defect.center_y_mm;
    radius = 0.5 * defect.diameter_mm;
  } else {
    double x0 = defect.vertices_xy_mm[0], x1 = x0;
    double y0 = defect.vertices_xy_mm[1], y1 = y0;
    for (std::size_t k = 0; k + 1 < defect.vertices_xy_mm.size(); k += 2) {
      x0 = std::min(x0, defect.vertices_xy_mm[k]);
      x1 = std::max(x1, defect.vertices_xy_mm[k]);
      y0 = std::min(y0, defect.vertices_xy_mm[k + 1]);
      y1 = std::max(y1, defect.vertices_xy_mm[k + 1]);
    }
    cx = 0.5 * (x0 + x1);
    cy = 0.5 * (y0 + y1);
    radius = 0.5 * std::hypot(x1 - x0, y1 - y0);
  }
  const double reach = half_width_mm_ * std::sqrt(2.0) + radius;
  if (n_ == 0 || cx * cx + cy * cy > reach * reach) return 1.0;
  return 1.0 - (1.0 - defect.transmission) * BlockedWeight(defect) / total_;
}

}  // namespace utcell::ultrasound
