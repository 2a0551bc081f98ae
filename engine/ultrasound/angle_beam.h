#pragma once

// A contact angle-beam probe: a circular element on a wedge, coupled to a
// solid, pulse-echo. The beam refracts at the wedge–solid interface by Snell's
// law; in the solid it is the multi-Gaussian beam (Wen & Breazeale) carried
// through the plane interface as Schmerr treats it (Fundamentals of Ultrasonic
// Phased Arrays, ch. 3; Schmerr & Song, Ultrasonic NDE Systems, ch. 9): each
// Gaussian term is propagated with an astigmatic pair of equivalent distances,
// in the plane of incidence D̄x = D_w + (c2/c1)(cos²θ1/cos²θ2) z and normal to
// it D̄y = D_w + (c2/c1) z, the in-plane coordinate scaled by cosθ1/cosθ2, and
// the whole beam multiplied by the plane-wave transmission coefficient. The
// couplant layer transmits no shear, so the interface is fluid–solid.
// Reflectors respond as in the Kirchhoff approximation with the reciprocity
// measurement model (Thompson–Gray): the echo is the transmission round trip ×
// the beam's normalised pressure squared at the reflector × its far-field
// backscatter amplitude A × λ2 / S (S the element's area).

#include <array>
#include <complex>

#include "engine/ultrasound/beam.h"

namespace utcell::ultrasound {

enum class WaveMode { kShear, kLongitudinal };

/// A solid with both bulk waves (m/s, kg/m³) and the amplitude attenuation of
/// each at the probe's frequency (Np/mm).
struct Solid {
  double longitudinal_m_per_s = 5920.0;
  double shear_m_per_s = 3230.0;
  double density_kg_per_m3 = 7850.0;
  double longitudinal_np_per_mm = 0.0;
  double shear_np_per_mm = 0.0;
};

/// The wedge: its incidence angle (the element's axis from the contact face's
/// normal), its longitudinal velocity, density and attenuation, and the height
/// of the element's centre above the contact face (along the face's normal).
/// Defaults: a Rexolite wedge (2330 m/s, 1050 kg/m³).
struct Wedge {
  double angle_deg = 38.66;
  double velocity_m_per_s = 2330.0;
  double density_kg_per_m3 = 1050.0;
  double attenuation_np_per_mm = 0.0;
  double height_mm = 8.0;
};

struct AngleBeamProbe {
  double frequency_mhz = 5.0;
  double element_diameter_mm = 6.35;
  double fractional_bandwidth = 0.6;  // −6 dB
  WaveMode mode = WaveMode::kShear;
  Wedge wedge;
};

/// Throws InvalidArgument("probe.frequency_mhz" / "probe.element_diameter_mm"
/// / "probe.fractional_bandwidth" / "probe.wedge.<member>") for values outside
/// 0.5–20 MHz, 1–50 mm, 0.1–1.5, angle 0–80°, velocity 500–6000 m/s, density
/// 500–5000 kg/m³, attenuation 0–2 Np/mm, height 1–100 mm.
void ValidateAngleBeamProbe(const AngleBeamProbe& probe);

/// Snell's law: the refracted angle (rad) for incidence θ1 from speed c1 into
/// speed c2; NaN beyond the critical angle (c2 sin θ1 / c1 > 1).
double RefractedAngle(double incident_rad, double c1, double c2);

/// The incidence angle (rad) that refracts into `refracted_rad` (the wedge
/// angle for a nominal 45/60/70° probe). Throws InvalidArgument
/// ("refracted_angle_deg") when none exists (c1 sin θ2 / c2 > 1 or θ2 outside
/// 0–89°).
double IncidenceForRefraction(double refracted_rad, double c1, double c2);

/// Energy transmission coefficient from a fluid (the couplant-coupled wedge,
/// ρ1, c1, incidence θ1) into the `mode` wave of a solid, Brekhovskikh's
/// impedances Z = ρc / cosθ: E_P = 4 Z1 Z_P cos²2θ_S / |Z_P cos²2θ_S + Z_S
/// sin²2θ_S + Z1|², E_S likewise with Z_S sin²2θ_S. Evanescent waves beyond
/// their critical angles make Z imaginary. In pulse-echo this is the round trip
/// T12·T21 by reciprocity. Returns 0 when the mode does not propagate.
double FluidSolidEnergyTransmission(double rho1, double c1, double incident_rad,
                                    const Solid& solid, WaveMode mode);

/// Reflection coefficient of a plane SV (mode kShear, angle θ from the
/// normal) or P wave at a stress-free surface into the same mode:
/// (sin2θ_S sin2θ_P − κ² cos²2θ_S) / (sin2θ_S sin2θ_P + κ² cos²2θ_S), κ =
/// cP/cS; complex (|R| = 1) beyond the critical angle.
std::complex<double> FreeSurfaceReflection(double angle_rad, const Solid& solid,
                                           WaveMode mode);

/// Everything of the probe that is fixed once the solid is known.
struct AngleBeamGeometry {
  double incident_rad = 0.0;
  double refracted_rad = 0.0;
  double wedge_path_mm = 0.0;  // element centre → exit point, h / cos θ1
  /// The exit (index) point's distance from the foot of the element centre on
  /// the contact face, towards the beam: h · tan θ1.
  double exit_offset_mm = 0.0;
  double wedge_delay_us = 0.0;  // one way, wedge path / c_wedge
  double solid_velocity_mm_per_us = 0.0;
};

/// The astigmatic MGB terms at one distance z in the solid (like BeamPlane):
/// D(x, y) = Σ c_n exp(dx_n x² + dy_n y²), x in the plane of incidence normal
/// to the refracted axis, y normal to that plane; no transmission coefficient,
/// no attenuation, no e^{ikz}.
struct AngleBeamPlane {
  int terms = 0;
  std::array<std::complex<double>, kMaxMgbTerms> c{};
  std::array<std::complex<double>, kMaxMgbTerms> dx{};
  std::array<std::complex<double>, kMaxMgbTerms> dy{};
};

class AngleBeam {
 public:
  /// Throws from ValidateAngleBeamProbe, InvalidArgument("solid.<member>")
  /// for an unphysical solid, and InvalidArgument("probe.wedge.angle_deg") when
  /// the chosen mode does not propagate at the wedge angle (beyond its critical
  /// angle).
  AngleBeam(const AngleBeamProbe& probe, const Solid& solid);

  const AngleBeamProbe& probe() const { return probe_; }
  const Solid& solid() const { return solid_; }
  const AngleBeamGeometry& geometry() const { return geometry_; }
  /// Round-trip energy transmission of the interface (FluidSolidEnergy…).
  double round_trip_transmission() const { return round_trip_; }
  /// Wavelength in the solid (mm) and the element's area (mm²).
  double wavelength_mm() const { return lambda2_; }
  double element_area_mm2() const { return area_; }
  /// Attenuation of the chosen mode in the solid, Np/mm.
  double solid_np_per_mm() const { return alpha2_; }
  /// Rayleigh distance k1 a² / 2 in the wedge (mm).
  double rayleigh_distance_mm() const { return rayleigh_; }
  /// The wedge-equivalent distances (D̄x, D̄y) at z mm into the solid.
  std::array<double, 2> EquivalentDistances(double z_mm) const;

  /// Plane at distance z >= 0 (mm) along the refracted axis from the exit
  /// point.
  AngleBeamPlane Plane(double z_mm) const;
  static std::complex<double> Evaluate(const AngleBeamPlane& plane, double x,
                                       double y);
  /// ∫ D(x, y)² dy over all y, analytically: Σ_nm c_n c_m e^{(dx_n+dx_m)x²}
  /// √(π / −(dy_n + dy_m)).
  static std::complex<double> SquaredLineIntegral(const AngleBeamPlane& plane,
                                                  double x);

  /// Kirchhoff backscatter of elements of a void in the solid (R = −1), as the
  /// factor λ2·A/S that multiplies D² (facets and spheres) or the line
  /// integral of D² (cylinders, per unit length):
  ///   sphere of radius b:   −b/2 · λ2/S
  ///   cylinder of radius b: −√(b / 2λ2) e^{−iπ/4} · λ2/S  (per mm of axis)
  ///   facet of area dA seen at cos ψ from its normal:  i cosψ dA / S.
  std::complex<double> SphereFactor(double radius_mm) const;
  std::complex<double> CylinderFactor(double radius_mm) const;
  std::complex<double> FacetFactor(double area_mm2, double cos_psi) const;

  /// The model's echo of an infinitely long side-drilled hole of radius b
  /// whose axis crosses the beam axis at right angles, normal to the plane of
  /// incidence, at sound path z (to its centre) in the solid: complex
  /// amplitude relative to the unit reference (what a DAC point is), with
  /// transmission, attenuation in wedge and solid (to the hole's surface,
  /// z − b) and the analytic line integral. No surface bounce. `x_mm`: the
  /// hole's offset from the axis in the plane of incidence.
  std::complex<double> InfiniteSdhEcho(double z_mm, double radius_mm,
                                       double x_mm = 0.0) const;

 private:
  AngleBeamProbe probe_;
  Solid solid_;
  AngleBeamGeometry geometry_;
  double round_trip_ = 0.0;
  double lambda2_ = 0.0;
  double area_ = 0.0;
  double alpha2_ = 0.0;
  double rayleigh_ = 0.0;
  double radius_ = 0.0;
  double c_ratio_ = 0.0;    // c2 / c1
  double cos_ratio_ = 0.0;  // cos θ1 / cos θ2
};

}  // namespace utcell::ultrasound
