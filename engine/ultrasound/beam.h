#pragma once

#include <array>
#include <complex>
#include <span>

#include "engine/ultrasound/materials.h"

namespace utcell::ultrasound {

/// An unfocused circular immersion probe (piston source).
struct Probe {
  double frequency_mhz = 2.25;
  double element_diameter_mm = 12.7;
};

/// Throws InvalidArgument("frequency_mhz" / "element_diameter_mm") unless
/// 0.1 <= frequency_mhz <= 100 and 0.5 <= element_diameter_mm <= 100.
void ValidateProbe(const Probe& probe);

/// Multi-Gaussian coefficient sets of shared/reference/ultrasound.md §3.
enum class MgbSet {
  k15,  // Huang & Breazeale / Schmerr, 15 terms
  k10,  // Wen & Breazeale, 10 terms
};

inline constexpr int kMaxMgbTerms = 15;

/// The A_n and B_n of a set (size 15 or 10).
std::span<const std::complex<double>> MgbA(MgbSet set);
std::span<const std::complex<double>> MgbB(MgbSet set);

/// Near-field length N = D² f / (4 c) in mm (c of `medium`).
double NearFieldLengthMm(const Probe& probe, const Material& medium);

/// Position of the last on-axis maximum of the exact piston field, (a² −
/// λ²/4)/λ, mm.
double LastOnAxisMaximumMm(const Probe& probe, const Material& medium);

/// Exact on-axis pressure of a baffled circular piston, normalised by rho c v0:
/// exp(i k z) − exp(i k sqrt(z² + a²)); |p| peaks at 2. z_mm >= 0 (throws
/// otherwise).
std::complex<double> ExactOnAxisPressure(const Probe& probe,
                                         const Material& medium, double z_mm);

/// The "optimal water path" window: the range [lo, hi] around the last on-axis
/// maximum where the exact on-axis |p| stays within `tolerance_db` of its peak
/// (2 rho c v0). For seed 000's 2.25 MHz, 12.7 mm probe the default 0.2 dB
/// gives 53.8–70.8 mm, which covers the paper's 58–70 mm (over 58–70 mm the
/// drop is 0.17 dB, reached at 70 mm; the near side is flatter, so 0.17 dB
/// gives 54.3–70.0 mm). Throws InvalidArgument("tolerance_db") unless 0 <
/// tolerance_db < 20.
struct WaterPathWindow {
  double lo_mm = 0.0;
  double peak_mm = 0.0;
  double hi_mm = 0.0;
};
inline constexpr double kOptimalWaterPathToleranceDb = 0.2;
WaterPathWindow OptimalWaterPath(
    const Probe& probe, const Material& medium,
    double tolerance_db = kOptimalWaterPathToleranceDb);

/// One straight segment of the beam's path along its axis; consecutive segments
/// meet at plane interfaces normal to the axis (paraxial, normal incidence).
struct PathSegment {
  const Material* material = nullptr;
  double length_mm = 0.0;
};

/// Everything of the MGB sum that is constant over one plane normal to the beam
/// axis: per term c_n = A_n / (1 + i B_n z/z_R) and d_n = −B_n / (a² (1 + i B_n
/// z/z_R)), with z the distance in equivalents of the probe's medium. Pressure
/// at lateral (x, y): amplitude · exp(i phase) · Σ c_n exp(d_n (x² + y²)).
struct BeamPlane {
  double z_equivalent_mm = 0.0;  // Σ (c_i / c_1) d_i
  double phase_rad = 0.0;        // Σ k_i d_i
  double amplitude = 1.0;  // product of interface transmission coefficients
  int terms = 0;
  std::array<std::complex<double>, kMaxMgbTerms> c{};
  std::array<std::complex<double>, kMaxMgbTerms> d{};
};

/// MGB model of a probe in its coupling medium (the fixed description; planes
/// are the per-call workspace). Pressure is normalised by rho_1 c_1 v0 of the
/// probe's medium.
class MgbBeam {
 public:
  /// Throws InvalidArgument from ValidateProbe / ValidateMaterial.
  MgbBeam(const Probe& probe, const Material& medium, MgbSet set = MgbSet::k15);

  const Probe& probe() const { return probe_; }
  const Material& medium() const { return medium_; }
  double radius_mm() const { return radius_mm_; }
  double wavenumber_per_mm() const { return k_; }
  double wavelength_mm() const { return 2.0 * kPi / k_; }
  double rayleigh_distance_mm() const { return z_rayleigh_mm_; }
  int terms() const { return static_cast<int>(a_.size()); }

  /// The plane at distance z_mm in the probe's own medium (z_mm >= 0, throws
  /// InvalidArgument("z_mm") otherwise).
  BeamPlane Plane(double z_mm) const;

  /// The plane after `path` (first segment in any medium; usually the probe's).
  /// Each interface multiplies the amplitude by the plane-wave pressure
  /// transmission coefficient 2 Z_{i+1} / (Z_i + Z_{i+1}); a segment of speed
  /// c_i and length d_i counts as (c_i / c_1) d_i of the probe's medium in the
  /// Gaussian terms. Throws InvalidArgument("path[i]...") for a null material
  /// or a negative length.
  BeamPlane PlaneAfter(std::span<const PathSegment> path) const;

  /// Plane for an equivalent distance plus a propagation phase, amplitude 1.
  BeamPlane PlaneAtEquivalent(double z_equivalent_mm, double phase_rad) const;

  /// Full MGB pressure at beam coordinates (mm) in the probe's medium.
  std::complex<double> Pressure(double x_mm, double y_mm, double z_mm) const;

  /// Pressure in a plane at lateral (x, y), including amplitude and phase.
  static std::complex<double> Evaluate(const BeamPlane& plane, double x_mm,
                                       double y_mm);
  /// The MGB sum alone (no amplitude, no propagation phase) at r² = x² + y².
  static std::complex<double> Sum(const BeamPlane& plane, double r2_mm2);

  /// Pressure on the grid xs × ys (row-major, out[j * xs.size() + i] at (xs[i],
  /// ys[j])), with amplitude and phase. Uses exp(d (x²+y²)) = exp(d x²) exp(d
  /// y²), so the cost per point is a few complex multiplies. `scratch` must
  /// hold at least terms · (xs.size() + ys.size()) values; out at least
  /// xs.size() · ys.size(). Throws InvalidArgument("scratch"/"out") when too
  /// small.
  static void EvaluateGrid(const BeamPlane& plane, std::span<const double> xs,
                           std::span<const double> ys,
                           std::span<std::complex<double>> scratch,
                           std::span<std::complex<double>> out);

 private:
  static constexpr double kPi = 3.14159265358979323846;
  Probe probe_;
  Material medium_;
  double radius_mm_ = 0.0;
  double k_ = 0.0;
  double z_rayleigh_mm_ = 0.0;
  std::span<const std::complex<double>> a_;
  std::span<const std::complex<double>> b_;
};

/// Diameter (mm) of the region around the axis where |p| >= on-axis |p| ·
/// 10^(−drop/20), found along +x in `plane` (first crossing, bisection to 1e-6
/// mm). Throws InvalidArgument("drop_db") unless drop_db > 0.
double BeamDiameterMm(const MgbBeam& beam, const BeamPlane& plane,
                      double drop_db = 6.0);

}  // namespace utcell::ultrasound
