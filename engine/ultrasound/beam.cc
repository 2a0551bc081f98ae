#include "engine/ultrasound/beam.h"

#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"
#include "engine/ultrasound/transmission.h"

namespace utcell::ultrasound {
namespace {

using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;

// shared/reference/ultrasound.md §3.
constexpr std::array<cd, 15> kA15 = {{
    {-2.9716, 8.6187},
    {-3.4811, 0.9687},
    {-1.3982, -0.8128},
    {0.0773, -0.3303},
    {2.8798, 1.6109},
    {0.1259, -0.0957},
    {-0.2641, -0.6723},
    {18.019, 7.8291},
    {0.0518, 0.0182},
    {-16.9438, -9.9384},
    {0.3708, 5.4522},
    {-6.6929, 4.0722},
    {-9.3638, -4.9998},
    {1.5872, -15.4212},
    {19.0024, 3.6850},
}};
constexpr std::array<cd, 15> kB15 = {{
    {4.1869, -5.1560},
    {3.8398, -10.8004},
    {3.4355, -16.3582},
    {2.4618, -27.7134},
    {5.4699, 28.6319},
    {1.9833, -33.2885},
    {2.9335, -22.0151},
    {6.3036, 36.7772},
    {1.3046, -38.4650},
    {6.5889, 37.0680},
    {5.5518, 22.4255},
    {5.4013, 16.7326},
    {5.1498, 11.1249},
    {4.9665, 5.6855},
    {4.6296, 0.3055},
}};
constexpr std::array<cd, 10> kA10 = {{
    {11.428, 0.95175},
    {0.06002, -0.08013},
    {-4.2743, -8.5562},
    {1.6576, 2.7015},
    {-5.0418, 3.2488},
    {1.1227, -0.68854},
    {-1.0106, -0.26955},
    {-2.5974, 3.2202},
    {-0.14840, -0.31193},
    {-0.20850, -0.23851},
}};
constexpr std::array<cd, 10> kB10 = {{
    {4.0697, 0.22726},
    {1.1531, -20.933},
    {4.4608, 5.1268},
    {4.3521, 14.997},
    {4.5443, 10.003},
    {3.8478, 20.078},
    {2.5280, -10.310},
    {3.3197, -4.8008},
    {1.9002, -15.820},
    {2.6340, 25.009},
}};

double Wavelength(const Probe& probe, const Material& medium) {
  return medium.velocity_mm_per_us() / probe.frequency_mhz;
}

// exp(z) for complex z, written out because std::exp(complex) is slower (it
// handles infinities and signed zeros we never see here).
inline cd FastExp(cd z) {
  const double m = std::exp(z.real());
  return {m * std::cos(z.imag()), m * std::sin(z.imag())};
}

}  // namespace

void ValidateProbe(const Probe& probe) {
  RequireInRange(probe.frequency_mhz, 0.1, 100.0, "frequency_mhz", "MHz");
  RequireInRange(probe.element_diameter_mm, 0.5, 100.0, "element_diameter_mm",
                 "mm");
}

std::span<const cd> MgbA(MgbSet set) {
  if (set == MgbSet::k10) return kA10;
  return kA15;
}
std::span<const cd> MgbB(MgbSet set) {
  if (set == MgbSet::k10) return kB10;
  return kB15;
}

double NearFieldLengthMm(const Probe& probe, const Material& medium) {
  ValidateProbe(probe);
  ValidateMaterial(medium);
  const double d = probe.element_diameter_mm;
  return d * d * probe.frequency_mhz / (4.0 * medium.velocity_mm_per_us());
}

double LastOnAxisMaximumMm(const Probe& probe, const Material& medium) {
  ValidateProbe(probe);
  ValidateMaterial(medium);
  const double a = 0.5 * probe.element_diameter_mm;
  const double lambda = Wavelength(probe, medium);
  return (a * a - 0.25 * lambda * lambda) / lambda;
}

std::complex<double> ExactOnAxisPressure(const Probe& probe,
                                         const Material& medium, double z_mm) {
  if (!(z_mm >= 0.0) || !std::isfinite(z_mm)) {
    std::ostringstream msg;
    msg << "z_mm = " << z_mm
        << " must be a finite distance >= 0 from the probe face";
    throw InvalidArgument("z_mm", msg.str());
  }
  const double a = 0.5 * probe.element_diameter_mm;
  const double k = 2.0 * kPi / Wavelength(probe, medium);
  return std::polar(1.0, k * z_mm) - std::polar(1.0, k * std::hypot(z_mm, a));
}

WaterPathWindow OptimalWaterPath(const Probe& probe, const Material& medium,
                                 double tolerance_db) {
  if (!(tolerance_db > 0.0 && tolerance_db < 20.0)) {
    std::ostringstream msg;
    msg << "tolerance_db = " << tolerance_db << " must lie in (0, 20) dB";
    throw InvalidArgument("tolerance_db", msg.str());
  }
  ValidateProbe(probe);
  ValidateMaterial(medium);
  const double a = 0.5 * probe.element_diameter_mm;
  const double lambda = Wavelength(probe, medium);
  auto magnitude = [&](double z) {
    return std::abs(ExactOnAxisPressure(probe, medium, z));
  };
  WaterPathWindow w;
  // Small pistons (a < λ/2) have no near-field maximum: the field falls from
  // the face.
  w.peak_mm = std::max(0.0, LastOnAxisMaximumMm(probe, medium));
  const double threshold =
      magnitude(w.peak_mm) * std::pow(10.0, -tolerance_db / 20.0);
  auto bisect = [&](double inside, double outside) {
    for (int i = 0; i < 200 && std::abs(outside - inside) > 1e-9; ++i) {
      const double mid = 0.5 * (inside + outside);
      (magnitude(mid) >= threshold ? inside : outside) = mid;
    }
    return 0.5 * (inside + outside);
  };
  // Below the peak |p| rises monotonically from the last zero, (a² − λ²)/(2λ).
  const double last_zero =
      std::max(0.0, (a * a - lambda * lambda) / (2.0 * lambda));
  w.lo_mm = magnitude(last_zero) >= threshold ? last_zero
                                              : bisect(w.peak_mm, last_zero);
  // Beyond the peak |p| falls monotonically to zero.
  double far = std::max(2.0 * w.peak_mm, 1.0);
  while (magnitude(far) >= threshold) far *= 2.0;
  w.hi_mm = bisect(w.peak_mm, far);
  return w;
}

MgbBeam::MgbBeam(const Probe& probe, const Material& medium, MgbSet set)
    : probe_(probe), medium_(medium), a_(MgbA(set)), b_(MgbB(set)) {
  ValidateProbe(probe);
  ValidateMaterial(medium);
  radius_mm_ = 0.5 * probe.element_diameter_mm;
  k_ = 2.0 * kPi / Wavelength(probe, medium);
  z_rayleigh_mm_ = 0.5 * k_ * radius_mm_ * radius_mm_;
}

BeamPlane MgbBeam::PlaneAtEquivalent(double z_equivalent_mm,
                                     double phase_rad) const {
  BeamPlane plane;
  plane.z_equivalent_mm = z_equivalent_mm;
  plane.phase_rad = phase_rad;
  plane.terms = terms();
  const double inv_a2 = 1.0 / (radius_mm_ * radius_mm_);
  const double zeta = z_equivalent_mm / z_rayleigh_mm_;
  for (int n = 0; n < plane.terms; ++n) {
    const cd q = 1.0 / (1.0 + cd(0.0, 1.0) * b_[n] * zeta);
    plane.c[n] = a_[n] * q;
    plane.d[n] = -b_[n] * inv_a2 * q;
  }
  return plane;
}

BeamPlane MgbBeam::Plane(double z_mm) const {
  if (!(z_mm >= 0.0) || !std::isfinite(z_mm)) {
    std::ostringstream msg;
    msg << "z_mm = " << z_mm
        << " must be a finite distance >= 0 from the probe face";
    throw InvalidArgument("z_mm", msg.str());
  }
  return PlaneAtEquivalent(z_mm, k_ * z_mm);
}

BeamPlane MgbBeam::PlaneAfter(std::span<const PathSegment> path) const {
  double z_eq = 0.0;
  double phase = 0.0;
  double amplitude = 1.0;
  const double c1 = medium_.velocity_mm_per_us();
  for (std::size_t i = 0; i < path.size(); ++i) {
    const PathSegment& s = path[i];
    const std::string field = "path[" + std::to_string(i) + "]";
    if (s.material == nullptr) {
      throw InvalidArgument(field + ".material", field + " has no material");
    }
    if (!(s.length_mm >= 0.0) || !std::isfinite(s.length_mm)) {
      std::ostringstream msg;
      msg << field << ".length_mm = " << s.length_mm
          << " must be a finite length >= 0";
      throw InvalidArgument(field + ".length_mm", msg.str());
    }
    const double ci = s.material->velocity_mm_per_us();
    z_eq += (ci / c1) * s.length_mm;
    phase += 2.0 * kPi * probe_.frequency_mhz / ci * s.length_mm;
    if (i > 0) {
      amplitude *= PressureTransmission(path[i - 1].material->impedance_mrayl(),
                                        s.material->impedance_mrayl());
    }
  }
  BeamPlane plane = PlaneAtEquivalent(z_eq, phase);
  plane.amplitude = amplitude;
  return plane;
}

std::complex<double> MgbBeam::Sum(const BeamPlane& plane, double r2_mm2) {
  cd sum = 0.0;
  for (int n = 0; n < plane.terms; ++n) {
    sum += plane.c[n] * FastExp(plane.d[n] * r2_mm2);
  }
  return sum;
}

std::complex<double> MgbBeam::Evaluate(const BeamPlane& plane, double x_mm,
                                       double y_mm) {
  return std::polar(plane.amplitude, plane.phase_rad) *
         Sum(plane, x_mm * x_mm + y_mm * y_mm);
}

std::complex<double> MgbBeam::Pressure(double x_mm, double y_mm,
                                       double z_mm) const {
  return Evaluate(Plane(z_mm), x_mm, y_mm);
}

void MgbBeam::EvaluateGrid(const BeamPlane& plane, std::span<const double> xs,
                           std::span<const double> ys, std::span<cd> scratch,
                           std::span<cd> out) {
  const std::size_t nx = xs.size();
  const std::size_t ny = ys.size();
  const std::size_t terms = static_cast<std::size_t>(plane.terms);
  if (scratch.size() < terms * (nx + ny)) {
    throw InvalidArgument("scratch", "scratch holds " +
                                         std::to_string(scratch.size()) +
                                         " values, needs terms*(nx+ny) = " +
                                         std::to_string(terms * (nx + ny)));
  }
  if (out.size() < nx * ny) {
    throw InvalidArgument(
        "out", "out holds " + std::to_string(out.size()) +
                   " values, needs nx*ny = " + std::to_string(nx * ny));
  }
  // ex[n][i] = c_n exp(d_n x_i²) (with the plane factor folded in), ey[n][j] =
  // exp(d_n y_j²): the grid is then a sum of rank-one products.
  cd* ex = scratch.data();
  cd* ey = scratch.data() + terms * nx;
  const cd factor = std::polar(plane.amplitude, plane.phase_rad);
  for (std::size_t n = 0; n < terms; ++n) {
    const cd cn = factor * plane.c[n];
    for (std::size_t i = 0; i < nx; ++i) {
      ex[n * nx + i] = cn * FastExp(plane.d[n] * (xs[i] * xs[i]));
    }
    for (std::size_t j = 0; j < ny; ++j) {
      ey[n * ny + j] = FastExp(plane.d[n] * (ys[j] * ys[j]));
    }
  }
  for (std::size_t j = 0; j < ny; ++j) {
    cd* row = out.data() + j * nx;
    for (std::size_t i = 0; i < nx; ++i) row[i] = 0.0;
    for (std::size_t n = 0; n < terms; ++n) {
      const cd e = ey[n * ny + j];
      const double er = e.real();
      const double ei = e.imag();
      const cd* exn = ex + n * nx;
      for (std::size_t i = 0; i < nx; ++i) {
        // Written out so the compiler vectorises it (complex operator* checks
        // NaN).
        const double xr = exn[i].real();
        const double xi = exn[i].imag();
        row[i] += cd(xr * er - xi * ei, xr * ei + xi * er);
      }
    }
  }
}

double BeamDiameterMm(const MgbBeam& beam, const BeamPlane& plane,
                      double drop_db) {
  if (!(drop_db > 0.0) || !std::isfinite(drop_db)) {
    std::ostringstream msg;
    msg << "drop_db = " << drop_db << " must be a positive level drop in dB";
    throw InvalidArgument("drop_db", msg.str());
  }
  const double threshold =
      std::abs(MgbBeam::Sum(plane, 0.0)) * std::pow(10.0, -drop_db / 20.0);
  auto inside = [&](double x) {
    return std::abs(MgbBeam::Sum(plane, x * x)) >= threshold;
  };
  const double step = 0.002 * beam.radius_mm();
  double x = 0.0;
  const double limit = 20.0 * beam.radius_mm() +
                       4.0 * plane.z_equivalent_mm * beam.wavelength_mm() /
                           beam.probe().element_diameter_mm;
  while (x < limit && inside(x + step)) x += step;
  if (x >= limit) return std::numeric_limits<double>::quiet_NaN();
  double lo = x;
  double hi = x + step;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (inside(mid) ? lo : hi) = mid;
  }
  return lo + hi;
}

}  // namespace utcell::ultrasound
