#include "engine/ultrasound/angle_beam.h"

#include <cmath>
#include <limits>
#include <span>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::ultrasound {
namespace {

using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;
constexpr MgbSet kSet = MgbSet::k15;

// cos θ for sin θ = s: real below 1, +i√(s² − 1) beyond (an evanescent wave).
cd CosFromSin(double s) {
  const double c2 = 1.0 - s * s;
  return c2 >= 0.0 ? cd(std::sqrt(c2), 0.0) : cd(0.0, std::sqrt(-c2));
}

inline cd FastExp(cd z) {
  const double m = std::exp(z.real());
  return {m * std::cos(z.imag()), m * std::sin(z.imag())};
}

void ValidateSolid(const Solid& s) {
  RequireInRange(s.longitudinal_m_per_s, 500.0, 12000.0,
                 "solid.longitudinal_m_per_s", "m/s");
  RequireInRange(s.shear_m_per_s, 300.0,
                 s.longitudinal_m_per_s / std::sqrt(2.0), "solid.shear_m_per_s",
                 "m/s");
  RequireInRange(s.density_kg_per_m3, 500.0, 25000.0, "solid.density_kg_per_m3",
                 "kg/m3");
  RequireInRange(s.longitudinal_np_per_mm, 0.0, 2.0,
                 "solid.longitudinal_np_per_mm", "Np/mm");
  RequireInRange(s.shear_np_per_mm, 0.0, 2.0, "solid.shear_np_per_mm", "Np/mm");
}

}  // namespace

void ValidateAngleBeamProbe(const AngleBeamProbe& p) {
  RequireInRange(p.frequency_mhz, 0.5, 20.0, "probe.frequency_mhz", "MHz");
  RequireInRange(p.element_diameter_mm, 1.0, 50.0, "probe.element_diameter_mm",
                 "mm");
  RequireInRange(p.fractional_bandwidth, 0.1, 1.5,
                 "probe.fractional_bandwidth");
  RequireInRange(p.wedge.angle_deg, 0.0, 80.0, "probe.wedge.angle_deg", "deg");
  RequireInRange(p.wedge.velocity_m_per_s, 500.0, 6000.0,
                 "probe.wedge.velocity_m_per_s", "m/s");
  RequireInRange(p.wedge.density_kg_per_m3, 500.0, 5000.0,
                 "probe.wedge.density_kg_per_m3", "kg/m3");
  RequireInRange(p.wedge.attenuation_np_per_mm, 0.0, 2.0,
                 "probe.wedge.attenuation_np_per_mm", "Np/mm");
  RequireInRange(p.wedge.height_mm, 1.0, 100.0, "probe.wedge.height_mm", "mm");
}

double RefractedAngle(double incident_rad, double c1, double c2) {
  const double s = c2 / c1 * std::sin(incident_rad);
  if (!(std::abs(s) <= 1.0)) return std::numeric_limits<double>::quiet_NaN();
  return std::asin(s);
}

double IncidenceForRefraction(double refracted_rad, double c1, double c2) {
  RequireInRange(refracted_rad / kDeg, 0.0, 89.0, "refracted_angle_deg", "deg");
  const double s = c1 / c2 * std::sin(refracted_rad);
  Require(s <= 1.0, "refracted_angle_deg", [&] {
    return ValueMessage("refracted_angle_deg", refracted_rad / kDeg,
                        " deg cannot be reached: the wave in the solid is "
                        "slower than in the wedge only up to asin(c2/c1)");
  });
  return std::asin(s);
}

double FluidSolidEnergyTransmission(double rho1, double c1, double incident_rad,
                                    const Solid& solid, WaveMode mode) {
  const double s1 = std::sin(incident_rad);
  const double cp = solid.longitudinal_m_per_s, cs = solid.shear_m_per_s;
  const double sp = s1 * cp / c1, ss = s1 * cs / c1;
  if (mode == WaveMode::kShear ? ss > 1.0 : sp > 1.0) return 0.0;
  const double rho2 = solid.density_kg_per_m3;
  const double z1 = rho1 * c1 / std::cos(incident_rad);
  const cd zp = rho2 * cp / CosFromSin(sp);
  const cd zs = rho2 * cs / CosFromSin(ss);
  const cd sin2s = 2.0 * ss * CosFromSin(ss);
  const double cos2s = 1.0 - 2.0 * ss * ss;
  const cd total = zp * cos2s * cos2s + zs * sin2s * sin2s;
  const double denom = std::norm(total + z1);
  if (mode == WaveMode::kShear) {
    return 4.0 * z1 * (zs * sin2s * sin2s).real() / denom;
  }
  return 4.0 * z1 * zp.real() * cos2s * cos2s / denom;
}

cd FreeSurfaceReflection(double angle_rad, const Solid& solid, WaveMode mode) {
  const double kappa = solid.longitudinal_m_per_s / solid.shear_m_per_s;
  const double s = std::sin(angle_rad);
  const double ss = mode == WaveMode::kShear ? s : s / kappa;
  const double sp = mode == WaveMode::kShear ? s * kappa : s;
  const cd sin2s = 2.0 * ss * CosFromSin(ss);
  const cd sin2p = 2.0 * sp * CosFromSin(sp);
  const double cos2s = 1.0 - 2.0 * ss * ss;
  const cd a = sin2s * sin2p;
  const double b = kappa * kappa * cos2s * cos2s;
  return (a - b) / (a + b);
}

AngleBeam::AngleBeam(const AngleBeamProbe& probe, const Solid& solid)
    : probe_(probe), solid_(solid) {
  ValidateAngleBeamProbe(probe);
  ValidateSolid(solid);
  const bool shear = probe.mode == WaveMode::kShear;
  const double c1 = probe.wedge.velocity_m_per_s;
  const double c2 = shear ? solid.shear_m_per_s : solid.longitudinal_m_per_s;
  const double t1 = probe.wedge.angle_deg * kDeg;
  const double t2 = RefractedAngle(t1, c1, c2);
  Require(std::isfinite(t2) && t2 < 89.0 * kDeg, "probe.wedge.angle_deg", [&] {
    return ValueMessage(
        "angle_deg", probe.wedge.angle_deg,
        std::string(" deg lies beyond the critical angle of "
                    "the ") +
            (shear ? "shear" : "longitudinal") + " wave in the solid (" +
            FormatNumber(std::asin(std::min(1.0, c1 / c2)) / kDeg) + " deg)");
  });
  geometry_.incident_rad = t1;
  geometry_.refracted_rad = t2;
  geometry_.wedge_path_mm = probe.wedge.height_mm / std::cos(t1);
  geometry_.exit_offset_mm = probe.wedge.height_mm * std::tan(t1);
  geometry_.wedge_delay_us = geometry_.wedge_path_mm / (c1 * 1e-3);
  geometry_.solid_velocity_mm_per_us = c2 * 1e-3;
  round_trip_ = FluidSolidEnergyTransmission(probe.wedge.density_kg_per_m3, c1,
                                             t1, solid, probe.mode);
  lambda2_ = c2 * 1e-3 / probe.frequency_mhz;
  radius_ = 0.5 * probe.element_diameter_mm;
  area_ = kPi * radius_ * radius_;
  alpha2_ = shear ? solid.shear_np_per_mm : solid.longitudinal_np_per_mm;
  const double k1 = 2.0 * kPi * probe.frequency_mhz / (c1 * 1e-3);
  rayleigh_ = 0.5 * k1 * radius_ * radius_;
  c_ratio_ = c2 / c1;
  cos_ratio_ = std::cos(t1) / std::cos(t2);
}

std::array<double, 2> AngleBeam::EquivalentDistances(double z_mm) const {
  const double dw = geometry_.wedge_path_mm;
  return {dw + c_ratio_ * cos_ratio_ * cos_ratio_ * z_mm, dw + c_ratio_ * z_mm};
}

AngleBeamPlane AngleBeam::Plane(double z_mm) const {
  RequireNonNegative(z_mm, "z_mm");
  const std::array<double, 2> eq = EquivalentDistances(z_mm);
  const std::span<const cd> a = MgbA(kSet), b = MgbB(kSet);
  AngleBeamPlane plane;
  plane.terms = static_cast<int>(a.size());
  const double a2 = radius_ * radius_;
  const double sx = cos_ratio_ * cos_ratio_;
  for (int n = 0; n < plane.terms; ++n) {
    const cd qx = 1.0 + cd(0.0, 1.0) * b[n] * (eq[0] / rayleigh_);
    const cd qy = 1.0 + cd(0.0, 1.0) * b[n] * (eq[1] / rayleigh_);
    plane.c[n] = a[n] / (std::sqrt(qx) * std::sqrt(qy));
    plane.dx[n] = -b[n] * sx / (a2 * qx);
    plane.dy[n] = -b[n] / (a2 * qy);
  }
  return plane;
}

cd AngleBeam::Evaluate(const AngleBeamPlane& plane, double x, double y) {
  const double x2 = x * x, y2 = y * y;
  cd sum = 0.0;
  for (int n = 0; n < plane.terms; ++n) {
    sum += plane.c[n] * FastExp(plane.dx[n] * x2 + plane.dy[n] * y2);
  }
  return sum;
}

cd AngleBeam::SquaredLineIntegral(const AngleBeamPlane& plane, double x) {
  const double x2 = x * x;
  cd sum = 0.0;
  for (int n = 0; n < plane.terms; ++n) {
    for (int m = 0; m < plane.terms; ++m) {
      sum += plane.c[n] * plane.c[m] *
             FastExp((plane.dx[n] + plane.dx[m]) * x2) *
             std::sqrt(kPi / -(plane.dy[n] + plane.dy[m]));
    }
  }
  return sum;
}

cd AngleBeam::SphereFactor(double radius_mm) const {
  return -0.5 * radius_mm * lambda2_ / area_;
}

cd AngleBeam::CylinderFactor(double radius_mm) const {
  return -std::sqrt(radius_mm / (2.0 * lambda2_)) *
         std::polar(1.0, -0.25 * kPi) * (lambda2_ / area_);
}

cd AngleBeam::FacetFactor(double area_mm2, double cos_psi) const {
  return cd(0.0, std::abs(cos_psi) * area_mm2 / area_);
}

cd AngleBeam::InfiniteSdhEcho(double z_mm, double radius_mm,
                              double x_mm) const {
  RequirePositive(radius_mm, "radius_mm");
  Require(z_mm > radius_mm, "z_mm", [&] {
    return ValueMessage("z_mm", z_mm, " mm must exceed the hole's radius");
  });
  const double surface = z_mm - radius_mm;
  const double loss = std::exp(
      -2.0 * (probe_.wedge.attenuation_np_per_mm * geometry_.wedge_path_mm +
              alpha2_ * surface));
  return round_trip_ * loss * CylinderFactor(radius_mm) *
         SquaredLineIntegral(Plane(surface), x_mm);
}

}  // namespace utcell::ultrasound
