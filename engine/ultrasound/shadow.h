#pragma once

#include <complex>
#include <span>
#include <vector>

#include "engine/ultrasound/beam.h"

namespace utcell::ultrasound {

/// A defect as the beam sees it: a flat obstacle in a plane normal to the
/// transmitter's axis, `z_mm` (geometric path length) from the transmitter
/// face. Coordinates (mm) are beam-plane coordinates: along the transmitter's
/// local X and Y, origin on its axis. No dependency on engine/parts: the caller
/// converts its defects into this form.
struct BeamDefect {
  enum class Shape { kDisc, kPolygon };
  Shape shape = Shape::kDisc;
  double z_mm = 0.0;
  double center_x_mm = 0.0;  // disc
  double center_y_mm = 0.0;
  double diameter_mm = 0.0;
  std::vector<double>
      vertices_xy_mm;  // polygon: x0, y0, x1, y1, ... (>= 3 vertices)
  /// Pressure transmission through the blocked part: 0 = air gap (fully
  /// blocking), 1 = transparent.
  double transmission = 0.0;
};

inline constexpr int kMaxPolygonVertices = 64;

/// Throws InvalidArgument("diameter_mm" / "vertices_xy_mm" / "transmission" /
/// "z_mm") for a disc with diameter <= 0, a polygon with fewer than 3 or more
/// than kMaxPolygonVertices vertices (or an odd coordinate count), transmission
/// outside [0, 1], or a negative or non-finite z_mm / coordinate.
void ValidateBeamDefect(const BeamDefect& defect);

/// Grid options of a shadow kernel.
struct ShadowKernelOptions {
  double cell_mm = 0.0;  // 0: λ/8 of the transmitter's medium
  double max_half_width_mm = 60.0;
  double truncation_tolerance =
      1e-3;  // |grid total − exact total| / |exact total|
};

/// Precomputed beam weight p_T · p_R at one defect plane (the per-job workspace
/// of the shadow model): a square grid centred on the axis with per-row prefix
/// sums, so that the blocked weight of a defect costs one interval lookup per
/// grid row it covers.
class ShadowKernel {
 public:
  ShadowKernel() = default;

  /// `tx_plane` and `rx_plane` are the transmitter's and receiver's fields at
  /// the defect plane (each from its own probe, at its own distance). The grid
  /// grows until its total weight agrees with the exact (analytic Gaussian)
  /// integral within options.truncation_tolerance, up to
  /// options.max_half_width_mm. Throws InvalidArgument("cell_mm") for a
  /// negative cell or one giving > 4096 cells per side,
  /// Infeasible("max_half_width_mm") if the tolerance cannot be reached.
  ShadowKernel(const MgbBeam& tx, const BeamPlane& tx_plane,
               const BeamPlane& rx_plane, double z_mm,
               const ShadowKernelOptions& options = {});

  double z_mm() const { return z_mm_; }
  double half_width_mm() const { return half_width_mm_; }
  double cell_mm() const { return cell_mm_; }
  int cells_per_side() const { return n_; }
  /// Integral of p_T · p_R over the whole plane (exact, from the Gaussian
  /// terms), mm².
  std::complex<double> total_weight() const { return total_; }
  /// The same over the grid (checks the truncation).
  std::complex<double> grid_weight() const { return grid_total_; }

  /// Integral of p_T · p_R over the part of the plane the defect covers (mm²),
  /// with sub-cell accuracy along x (prefix sums interpolated at the shape's
  /// edges). Assumes a validated defect; a polygon must not self-intersect
  /// (even-odd rule).
  std::complex<double> BlockedWeight(const BeamDefect& defect) const;

  /// Complex factor on the received signal, 1 − (1 − τ) · blocked / total.
  /// Returns 1 without touching the grid when the defect's bounding circle
  /// misses the grid.
  std::complex<double> ShadowFactor(const BeamDefect& defect) const;

 private:
  double z_mm_ = 0.0;
  double half_width_mm_ = 0.0;
  double cell_mm_ = 0.0;
  int n_ = 0;
  std::complex<double> total_ = 0.0;
  std::complex<double> grid_total_ = 0.0;
  // Row j, entry i: sum of the weights of cells 0..i−1 of that row ((n + 1) per
  // row).
  std::vector<std::complex<double>> prefix_;
};

/// Exact integral over the plane of the product of two MGB fields (both planes'
/// amplitudes and phases included): Σ_n Σ_m c_n c'_m π / −(d_n + d'_m), mm².
std::complex<double> ProductIntegral(const BeamPlane& p1, const BeamPlane& p2);

}  // namespace utcell::ultrasound
