#include "engine/welds/weld_echoes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/require.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/pulse.h"

namespace utcell::welds {
namespace {

using cd = std::complex<double>;
using Eigen::Vector3d;
using ultrasound::AngleBeam;
using ultrasound::AngleBeamPlane;
using ultrasound::Arrival;

constexpr double kPi = 3.14159265358979323846;
constexpr double kEps = 1e-9;

// Roots of A t² + B t + C = 0, numerically stable; false without real roots.
bool Quadratic(double a, double b, double c, double* t1, double* t2) {
  const double disc = b * b - 4.0 * a * c;
  if (a < 1e-15 || disc < 0.0) return false;
  const double q = -0.5 * (b + std::copysign(std::sqrt(disc), b));
  double r1 = q / a, r2 = q != 0.0 ? c / q : -b / a;
  if (r1 > r2) std::swap(r1, r2);
  *t1 = r1;
  *t2 = r2;
  return true;
}

// Distance along u from p to the surface (inner: true), or nothing.
std::optional<double> ToSurface(const Wall& w, const Vector3d& p,
                                const Vector3d& u, bool inner) {
  if (w.flat) {
    const double depth = (p - w.plane_point).dot(w.plane_normal);
    const double un = u.dot(w.plane_normal);
    const double t = inner ? (un > 0 ? (w.thickness_mm - depth) / un : -1.0)
                           : (un < 0 ? -depth / un : -1.0);
    if (t > kEps) return t;
    return std::nullopt;
  }
  if (w.elbow) return ElbowRayToSurface(w.elbow_wall, p, u, inner);
  const WallCylinder& c = w.cylinder;
  const Vector3d q = p - c.axis_point;
  const Vector3d qp = q - q.dot(c.axis_dir) * c.axis_dir;
  const Vector3d up = u - u.dot(c.axis_dir) * c.axis_dir;
  const double r = inner ? c.inner_radius_mm : c.outer_radius_mm;
  double t1 = 0, t2 = 0;
  if (!Quadratic(up.squaredNorm(), 2.0 * qp.dot(up), qp.squaredNorm() - r * r,
                 &t1, &t2)) {
    return std::nullopt;
  }
  if (inner) {
    if (t1 > kEps) return t1;
    return std::nullopt;
  }
  if (t2 > kEps) return t2;
  return std::nullopt;
}

// Normal at a surface point pointing into the wall.
Vector3d IntoWall(const Wall& w, const Vector3d& p, bool inner) {
  if (w.flat) return inner ? -w.plane_normal : w.plane_normal;
  if (w.elbow) {
    const Vector3d radial = LocateInElbow(w.elbow_wall, p).radial;
    return inner ? radial : Vector3d(-radial);
  }
  const Vector3d q = p - w.cylinder.axis_point;
  const Vector3d radial =
      (q - q.dot(w.cylinder.axis_dir) * w.cylinder.axis_dir).normalized();
  return inner ? radial : -radial;
}

// The point of `surface` nearest p along that surface's normal.
Vector3d Foot(const Wall& w, const Vector3d& p, bool inner) {
  if (w.flat) {
    const double depth = (p - w.plane_point).dot(w.plane_normal);
    const double target = inner ? w.thickness_mm : 0.0;
    return p + (target - depth) * w.plane_normal;
  }
  if (w.elbow) {
    const ElbowPoint e = LocateInElbow(w.elbow_wall, p);
    const double r =
        inner ? w.elbow_wall.inner_radius_mm : w.elbow_wall.outer_radius_mm;
    return p + (r - e.distance_mm) * e.radial;
  }
  const WallCylinder& c = w.cylinder;
  const Vector3d q = p - c.axis_point;
  const Vector3d along = q.dot(c.axis_dir) * c.axis_dir;
  const Vector3d radial = (q - along).normalized();
  return c.axis_point + along +
         (inner ? c.inner_radius_mm : c.outer_radius_mm) * radial;
}

std::uint64_t Mix(std::uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// In-place radix-2 FFT (n a power of two); inverse without the 1/n.
void Fft(std::vector<cd>* data, bool inverse) {
  std::vector<cd>& a = *data;
  const std::size_t n = a.size();
  for (std::size_t i = 1, j = 0; i < n; ++i) {
    std::size_t bit = n >> 1;
    for (; j & bit; bit >>= 1) j ^= bit;
    j ^= bit;
    if (i < j) std::swap(a[i], a[j]);
  }
  for (std::size_t len = 2; len <= n; len <<= 1) {
    const cd w = std::polar(1.0, (inverse ? 2.0 : -2.0) * kPi / len);
    for (std::size_t i = 0; i < n; i += len) {
      cd wk = 1.0;
      for (std::size_t k = 0; k < len / 2; ++k) {
        const cd u = a[i + k], v = a[i + k + len / 2] * wk;
        a[i + k] = u + v;
        a[i + k + len / 2] = u - v;
        wk *= w;
      }
    }
  }
}

// Envelope |x + i H x| of x[begin, end) (zero-padded to a power of two).
std::vector<double> AnalyticEnvelope(std::span<const std::int16_t> x, int begin,
                                     int end) {
  const int n = end - begin;
  std::size_t size = 1;
  while (size < static_cast<std::size_t>(2 * n)) size <<= 1;
  std::vector<cd> a(size, 0.0);
  for (int j = 0; j < n; ++j) a[j] = static_cast<double>(x[begin + j]);
  Fft(&a, false);
  // Keep DC and Nyquist, double the positive frequencies, drop the rest.
  for (std::size_t k = 1; k < size; ++k) {
    if (2 * k < size) {
      a[k] *= 2.0;
    } else if (2 * k > size) {
      a[k] = 0.0;
    }
  }
  Fft(&a, true);
  std::vector<double> env(n);
  for (int j = 0; j < n; ++j) env[j] = std::abs(a[j]) / size;
  return env;
}

}  // namespace

Wall WallOf(const WeldGeometry& geometry) {
  Wall w;
  w.flat = false;
  w.cylinder = geometry.wall();
  w.elbow = geometry.elbow();
  if (w.elbow) w.elbow_wall = geometry.elbow_wall();
  w.thickness_mm = geometry.part().wall_mm;
  return w;
}

BeamPath TraceBeam(const Wall& wall, const AngleBeam& beam,
                   const Vector3d& exit_point, const Vector3d& dir, int legs) {
  BeamPath path;
  const Vector3d n0 = IntoWall(wall, exit_point, false);
  Vector3d b = n0.cross(dir);
  b = b.norm() < 1e-9 ? Vector3d(n0.unitOrthogonal())
                      : Vector3d(b.normalized());
  Vector3d p = exit_point, u = dir.normalized();
  double before = 0.0;
  cd bounces = 1.0;
  for (int k = 0; k < std::min(legs, kMaxLegs); ++k) {
    const bool inner = k % 2 == 0;
    const std::optional<double> t = ToSurface(wall, p, u, inner);
    if (!t) break;
    BeamLeg& leg = path.leg[path.legs++];
    leg.start = p;
    leg.dir = u;
    leg.ey = (b - b.dot(u) * u).normalized();
    leg.ex = leg.ey.cross(u);
    leg.path_before_mm = before;
    leg.length_mm = *t;
    leg.bounces = bounces;
    const Vector3d hit = p + *t * u;
    const Vector3d n = IntoWall(wall, hit, inner);
    leg.ends_on = inner ? 1 : 2;
    leg.end_normal = n;
    leg.end_incidence_rad = std::acos(std::min(1.0, std::abs(u.dot(n))));
    bounces *= ultrasound::FreeSurfaceReflection(
        leg.end_incidence_rad, beam.solid(), beam.probe().mode);
    u = (u - 2.0 * u.dot(n) * n).normalized();
    p = hit;
    before += *t;
  }
  return path;
}

EchoModel::EchoModel(const Wall& wall, const AngleBeam& beam,
                     std::vector<Scatterer> scatterers,
                     const EchoOptions& options)
    : wall_(wall),
      beam_(beam),
      scatterers_(std::move(scatterers)),
      options_(options) {
  RequireInRange(options.legs, 1, kMaxLegs, "options.legs");
  Require(options.grain_db <= 0.0, "options.grain_db", [&] {
    return ValueMessage("grain_db", options.grain_db,
                        " dB must be <= 0 (relative to a 2.4 mm SDH)");
  });
  RequireInRange(options.cull_beam_radii, 1.0, 20.0, "options.cull_beam_radii");
  // Planes for sound paths up to the longest leg sequence (with margin for
  // curved walls); beyond, computed directly.
  const double theta = beam_.geometry().refracted_rad;
  const double per_leg = wall_.thickness_mm / std::max(0.05, std::cos(theta));
  const double z_max = (options.legs + 1) * per_leg + 20.0;
  const int n = static_cast<int>(std::ceil(z_max / plane_step_mm_)) + 2;
  planes_.reserve(n);
  for (int i = 0; i < n; ++i) {
    planes_.push_back(beam_.Plane(i * plane_step_mm_));
  }
  // The grain's reference: a 2.4 mm SDH's echo along the path.
  if (std::isfinite(options.grain_db)) {
    grain_sdh_.resize(n);
    for (int i = 0; i < n; ++i) {
      grain_sdh_[i] = std::abs(
          beam_.InfiniteSdhEcho(std::max(1.3, i * plane_step_mm_), 1.2));
    }
  }
  loss_wedge_ = std::exp(-2.0 * beam_.probe().wedge.attenuation_np_per_mm *
                         beam_.geometry().wedge_path_mm);
}

AngleBeamPlane EchoModel::PlaneAt(double z_mm) const {
  const double u = std::max(0.0, z_mm) / plane_step_mm_;
  const int i = static_cast<int>(u);
  if (i + 1 >= static_cast<int>(planes_.size())) {
    return beam_.Plane(std::max(0.0, z_mm));
  }
  const double f = u - i;
  const AngleBeamPlane& a = planes_[i];
  const AngleBeamPlane& b = planes_[i + 1];
  AngleBeamPlane out;
  out.terms = a.terms;
  for (int n = 0; n < a.terms; ++n) {
    out.c[n] = a.c[n] + f * (b.c[n] - a.c[n]);
    out.dx[n] = a.dx[n] + f * (b.dx[n] - a.dx[n]);
    out.dy[n] = a.dy[n] + f * (b.dy[n] - a.dy[n]);
  }
  return out;
}

double EchoModel::TimeOfPath(double path_mm) const {
  return 2.0 * beam_.geometry().wedge_delay_us +
         2.0 * path_mm / beam_.geometry().solid_velocity_mm_per_us;
}

double EchoModel::PathOfTime(double time_us) const {
  return 0.5 * (time_us - 2.0 * beam_.geometry().wedge_delay_us) *
         beam_.geometry().solid_velocity_mm_per_us;
}

Vector3d EchoModel::RefractedDirection(const Vector3d& normal,
                                       const Vector3d& across) const {
  const double t = beam_.geometry().refracted_rad;
  return (std::cos(t) * normal + std::sin(t) * across).normalized();
}

void EchoModel::AddScatterers(const BeamLeg& leg,
                              std::vector<Arrival>* out) const {
  const double a = 0.5 * beam_.probe().element_diameter_mm;
  const double lambda = beam_.wavelength_mm();
  const double alpha = beam_.solid_np_per_mm();
  const cd common =
      beam_.round_trip_transmission() * loss_wedge_ * leg.bounces * leg.bounces;
  const ultrasound::Solid& solid = beam_.solid();
  const ultrasound::WaveMode mode = beam_.probe().mode;
  for (const Scatterer& s : scatterers_) {
    const bool corner = s.corner != 0;
    if (corner && s.corner != leg.ends_on) continue;
    const Vector3d w = s.p - leg.start;
    const double z = w.dot(leg.dir);
    double x = w.dot(leg.ex), y = w.dot(leg.ey);
    double z_use = z;
    if (!corner && (z < 0.0 || z > leg.length_mm)) continue;
    if (corner) {
      // The corner trap: every ray returns with the path of the corner's own.
      const Vector3d foot = Foot(wall_, s.p, s.corner == 1);
      z_use = (foot - leg.start).dot(leg.dir);
      if (z_use < 0.0) continue;
    } else if (s.kind != Scatterer::Kind::kFacet) {
      z_use = z - s.radius_mm;
    }
    const double total = leg.path_before_mm + z_use;
    const double radius = a + lambda * total / a;
    const double cull = options_.cull_beam_radii * radius;
    if (x * x + y * y > cull * cull) continue;
    const AngleBeamPlane plane = PlaneAt(total);
    cd amp = 0.0;
    switch (s.kind) {
      case Scatterer::Kind::kSphere: {
        const cd d = AngleBeam::Evaluate(plane, x, y);
        amp = beam_.SphereFactor(s.radius_mm) * d * d;
        break;
      }
      case Scatterer::Kind::kCylinder: {
        const cd d = AngleBeam::Evaluate(plane, x, y);
        amp = beam_.CylinderFactor(s.radius_mm) * s.size * d * d;
        break;
      }
      case Scatterer::Kind::kFacet: {
        const double cos_psi = s.dir.dot(leg.dir);
        if (!corner) {
          const cd d = AngleBeam::Evaluate(plane, x, y);
          amp = beam_.FacetFactor(s.size, cos_psi) * d * d;
          break;
        }
        // Two rays per facet: face first (at the facet) and surface first
        // (at its image in the surface), both bounced twice.
        const Vector3d hit = leg.start + leg.length_mm * leg.dir;
        const Vector3d image =
            s.p - 2.0 * (s.p - hit).dot(leg.end_normal) * leg.end_normal;
        const Vector3d wi = image - leg.start;
        const cd d1 = AngleBeam::Evaluate(plane, x, y);
        const cd d2 =
            AngleBeam::Evaluate(plane, wi.dot(leg.ex), wi.dot(leg.ey));
        const double psi = std::acos(std::min(1.0, std::abs(cos_psi)));
        const cd r = ultrasound::FreeSurfaceReflection(leg.end_incidence_rad,
                                                       solid, mode) *
                     ultrasound::FreeSurfaceReflection(psi, solid, mode);
        amp = beam_.FacetFactor(s.size, cos_psi) * r * (d1 * d1 + d2 * d2);
        break;
      }
    }
    amp *= common * std::exp(-2.0 * alpha * total);
    out->push_back({TimeOfPath(total), amp});
  }
}

void EchoModel::AddGrain(const BeamPath& path,
                         std::vector<Arrival>* out) const {
  if (!std::isfinite(options_.grain_db)) return;
  const double lambda = beam_.wavelength_mm();
  const double step = 0.5 * lambda;
  const double level = std::pow(10.0, options_.grain_db / 20.0);
  const ultrasound::PulseSpec pulse{beam_.probe().frequency_mhz,
                                    beam_.probe().fractional_bandwidth};
  // Arrivals 1/f apart overlap within the pulse's −6 dB duration.
  const double overlap =
      std::max(1.0, beam_.probe().frequency_mhz *
                        ultrasound::EnvelopeDuration6dbUs(pulse));
  const double per_arrival = level / std::sqrt(overlap);
  constexpr double kCell = 0.5;  // mm: the grain's place resolution
  for (int k = 0; k < path.legs; ++k) {
    const BeamLeg& leg = path.leg[k];
    const double factor = std::norm(leg.bounces);
    for (double z = 0.5 * step; z < leg.length_mm; z += step) {
      const double total = leg.path_before_mm + z;
      if (total <= 1.3) continue;
      const Vector3d p = leg.start + z * leg.dir;
      std::uint64_t key = options_.grain_seed;
      for (int i = 0; i < 3; ++i) {
        key = Mix(key ^ static_cast<std::uint64_t>(static_cast<std::int64_t>(
                            std::floor(p[i] / kCell))));
      }
      const double g1 =
          ultrasound::StandardNormalFromBits(static_cast<std::uint32_t>(key));
      const double g2 = ultrasound::StandardNormalFromBits(
          static_cast<std::uint32_t>(key >> 32));
      const std::size_t cell = std::min(
          grain_sdh_.size() - 1,
          static_cast<std::size_t>(std::lround(total / plane_step_mm_)));
      const double sdh = grain_sdh_[cell];
      const cd amp = per_arrival * sdh * factor * cd(g1, g2) / std::sqrt(2.0);
      out->push_back({TimeOfPath(total), amp});
    }
  }
}

void EchoModel::Arrivals(const Vector3d& exit_point, const Vector3d& normal,
                         const Vector3d& across,
                         std::vector<Arrival>* out) const {
  out->clear();
  const BeamPath path =
      TraceBeam(wall_, beam_, exit_point, RefractedDirection(normal, across),
                options_.legs);
  for (int k = 0; k < path.legs; ++k) AddScatterers(path.leg[k], out);
  AddGrain(path, out);
}

PoseFrame PoseOnWeld(const WeldGeometry& geometry, const ProbePose& pose) {
  Require(pose.side == 1 || pose.side == -1, "side",
          [] { return std::string("side must be +1 or -1"); });
  const WeldFrame f = geometry.Frame(pose.s_mm, pose.y_mm);
  if (geometry.elbow()) {
    // The beam points across the weld line, normal to its tangent at s (as
    // the RRPR holds the probe, its beam in the arm plane), not along the
    // torus' meridian, which turns out of the weld's normal plane by up to
    // the bend angle at the flanks. On the straight pipe the two are one.
    const double u = geometry.ParameterAt(pose.s_mm);
    const Vector3d tangent(-std::sin(u), std::cos(u), 0.0);
    const Vector3d across = tangent.cross(f.normal).normalized();
    return {f.p, f.normal, -pose.side * across};
  }
  return {f.p, f.normal, -pose.side * f.offset_dir};
}

double DacCurve::AmplitudeAt(double time_us) const {
  if (points.empty()) return 0.0;
  if (points.size() == 1) return points[0].amplitude;
  std::size_t i = 0;
  while (i + 2 < points.size() && time_us > points[i + 1].time_us) ++i;
  const DacPoint& a = points[i];
  const DacPoint& b = points[i + 1];
  const double f = (time_us - a.time_us) / (b.time_us - a.time_us);
  return std::exp(std::log(a.amplitude) +
                  f * (std::log(b.amplitude) - std::log(a.amplitude)));
}

DacCurve::Reach DacCurve::Locate(double time_us) const {
  if (points.empty()) return {};
  // Knots: the exit point, then the holes in time order.
  auto knot = [&](std::size_t i) -> std::array<double, 3> {
    if (i == 0) return {zero_time_us, 0.0, 0.0};
    const DacPoint& p = points[i - 1];
    return {p.centre_time_us, p.reflection_horizontal_mm,
            p.reflection_depth_mm};
  };
  std::size_t i = 0;
  while (i + 1 < points.size() && time_us > knot(i + 1)[0]) ++i;
  const std::array<double, 3> a = knot(i), b = knot(i + 1);
  const double f = (time_us - a[0]) / (b[0] - a[0]);
  return {a[1] + f * (b[1] - a[1]), a[2] + f * (b[2] - a[2])};
}

double DacCurve::TcgGainDb(double time_us, double full_scale_fraction) const {
  double largest = 0.0;
  for (const DacPoint& p : points) largest = std::max(largest, p.amplitude);
  return reference_gain_db + 20.0 * std::log10(full_scale_fraction / 0.8) +
         20.0 * std::log10(largest / AmplitudeAt(time_us));
}

DacCurve CalibrateDac(const AngleBeam& beam, const CalibrationBlock& block,
                      const ultrasound::AscanSettings& settings) {
  RequireInRange(block.thickness_mm, 5.0, 500.0, "block.thickness_mm", "mm");
  RequireInRange(block.hole_diameter_mm, 0.5, 10.0, "block.hole_diameter_mm",
                 "mm");
  RequireInRange(block.hole_length_mm, 5.0, 500.0, "block.hole_length_mm",
                 "mm");
  Require(!block.hole_depths_mm.empty() && block.hole_depths_mm.size() <= 20,
          "block.hole_depths_mm",
          [] { return std::string("1 to 20 hole depths are needed"); });
  const double r = 0.5 * block.hole_diameter_mm;
  for (std::size_t i = 0; i < block.hole_depths_mm.size(); ++i) {
    const double d = block.hole_depths_mm[i];
    RequireInRange(d, r + 1.0, block.thickness_mm - r - 1.0,
                   "block.hole_depths_mm[" + std::to_string(i) + "]", "mm");
  }
  Wall wall;
  wall.flat = true;
  wall.plane_point = Vector3d::Zero();
  wall.plane_normal = Vector3d(0, 0, -1);
  wall.thickness_mm = block.thickness_mm;
  const double theta = beam.geometry().refracted_rad;
  const double element = beam.wavelength_mm() / 4.0;
  DacCurve dac;
  // The model's amplitudes set the gain: the largest at 80 % of full scale.
  double largest = 0.0;
  for (double d : block.hole_depths_mm) {
    largest = std::max(largest,
                       std::abs(beam.InfiniteSdhEcho(d / std::cos(theta), r)));
  }
  ultrasound::AscanSettings s = settings;
  s.gain_db = 20.0 * std::log10(0.8 / (s.reference_fraction * largest));
  Require(s.gain_db >= -20.0 && s.gain_db <= 100.0, "settings.gain_db", [&] {
    return ValueMessage(
        "gain_db", s.gain_db,
        " dB would be needed to calibrate, outside -20..100 dB");
  });
  dac.reference_gain_db = s.gain_db;
  dac.zero_time_us = 2.0 * beam.geometry().wedge_delay_us;
  const ultrasound::PulseSpec pulse{beam.probe().frequency_mhz,
                                    beam.probe().fractional_bandwidth};
  const ultrasound::AscanSynthesizer synth(s, pulse);
  const double scale = s.reference_fraction * std::pow(10.0, s.gain_db / 20.0) *
                       synth.full_scale_counts();
  std::vector<std::int16_t> samples(synth.samples());
  std::vector<Arrival> arrivals;
  EchoOptions options;
  options.legs = 1;
  options.grain_db = -std::numeric_limits<double>::infinity();
  std::uint64_t index = 0;
  for (std::size_t h = 0; h < block.hole_depths_mm.size(); ++h) {
    const double d = block.hole_depths_mm[h];
    std::vector<Scatterer> hole;
    const int n = static_cast<int>(std::ceil(block.hole_length_mm / element));
    const double dl = block.hole_length_mm / n;
    for (int j = 0; j < n; ++j) {
      Scatterer sc;
      sc.kind = Scatterer::Kind::kCylinder;
      sc.p = Vector3d(-0.5 * block.hole_length_mm + (j + 0.5) * dl, 0.0, -d);
      sc.dir = Vector3d::UnitX();
      sc.radius_mm = r;
      sc.size = dl;
      hole.push_back(sc);
    }
    const EchoModel model(wall, beam, std::move(hole), options);
    const double path = d / std::cos(theta);
    const double half_gate = 1.0 + 4.0 / beam.probe().frequency_mhz;
    // The gate follows the hole's echo as the probe moves.
    auto gate = [&](double z, int* begin, int* end) {
      const double t_expected = model.TimeOfPath(z - r);
      *begin = static_cast<int>(std::floor(
          (t_expected - half_gate - s.start_delay_us) * s.sample_rate_mhz));
      *end = static_cast<int>(std::ceil(
          (t_expected + half_gate - s.start_delay_us) * s.sample_rate_mhz));
      Require(*begin >= 0 && *end <= synth.samples(),
              "settings.record_length_us", [&] {
                return "the record (start " + FormatNumber(s.start_delay_us) +
                       " us, " + FormatNumber(s.record_length_us) +
                       " us long) does not hold the echo of the hole at " +
                       FormatNumber(d) + " mm (" + FormatNumber(t_expected) +
                       " us)";
              });
    };
    DacPoint best;
    best.depth_mm = d;
    best.sound_path_mm = path;
    const double nominal = d * std::tan(theta);
    std::vector<double> ys, amps, times;
    for (int step = -40; step <= 40; ++step) {
      const double y = nominal + 0.2 * step;
      // The hole in the beam's coordinates from the exit point at y.
      const Eigen::Vector2d rel(y, d);  // (towards the hole, depth)
      const Eigen::Vector2d axis(std::sin(theta), std::cos(theta));
      const double z = rel.dot(axis);
      // The hole behind the exit point or at it: not a position to peak on.
      if (z < r + 1.0) continue;
      const double x = rel.x() * axis.y() - rel.y() * axis.x();
      const double modelled = std::abs(beam.InfiniteSdhEcho(z, r, x));
      if (modelled > best.model_amplitude) {
        best.model_amplitude = modelled;
        best.model_offset_mm = y;
      }
      model.Arrivals(Vector3d(0.0, y, 0.0), Vector3d(0, 0, -1),
                     Vector3d(0, -1, 0), &arrivals);
      const ultrasound::AscanInfo info =
          synth.Synthesize(arrivals, index++, samples);
      Require(!info.saturated, "settings.reference_fraction",
              [] { return std::string("the calibration A-scan saturates"); });
      int begin = 0, end = 0;
      gate(z, &begin, &end);
      const EnvelopePeak peak = FindEnvelopePeak(samples, begin, end);
      const double t = s.start_delay_us + peak.index / s.sample_rate_mhz;
      ys.push_back(y);
      amps.push_back(peak.value / scale);
      times.push_back(t);
      if (peak.value / scale > best.amplitude) {
        best.amplitude = peak.value / scale;
        best.time_us = t;
        best.peak_offset_mm = y;
        best.peak_counts = static_cast<int>(std::lround(peak.value));
      }
    }
    const SixDbExtent extent = FindSixDbExtent(ys, amps);
    best.centre_offset_mm = extent.mid();
    best.centre_time_us = InterpolateAt(ys, times, extent.mid());
    best.reflection_horizontal_mm = best.centre_offset_mm - r * std::sin(theta);
    best.reflection_depth_mm = d - r * std::cos(theta);
    dac.points.push_back(best);
  }
  std::sort(dac.points.begin(), dac.points.end(),
            [](const DacPoint& a, const DacPoint& b) {
              return a.time_us < b.time_us;
            });
  return dac;
}

SixDbExtent FindSixDbExtent(std::span<const double> x,
                            std::span<const double> a) {
  SixDbExtent e;
  const int n = static_cast<int>(a.size());
  if (n == 0) return e;
  for (int i = 1; i < n; ++i) {
    if (a[i] > a[e.peak]) e.peak = i;
  }
  const double half = 0.5 * a[e.peak];
  auto crossing = [&](int dir) {
    int k = e.peak;
    while (k + dir >= 0 && k + dir < n && a[k + dir] >= half) k += dir;
    if (k + dir < 0 || k + dir >= n) return x[k];
    const double f = (a[k] - half) / std::max(1e-300, a[k] - a[k + dir]);
    return x[k] + f * (x[k + dir] - x[k]);
  };
  e.lo = crossing(-1);
  e.hi = crossing(1);
  return e;
}

double InterpolateAt(std::span<const double> x, std::span<const double> v,
                     double at) {
  const int n = static_cast<int>(x.size());
  if (n == 0) return 0.0;
  if (at <= x[0]) return v[0];
  for (int i = 0; i + 1 < n; ++i) {
    if (at <= x[i + 1]) {
      const double f = (at - x[i]) / (x[i + 1] - x[i]);
      return v[i] + f * (v[i + 1] - v[i]);
    }
  }
  return v[n - 1];
}

EnvelopePeak FindEnvelopePeak(std::span<const std::int16_t> samples, int begin,
                              int end) {
  const int n = static_cast<int>(samples.size());
  begin = std::clamp(begin, 0, n);
  end = std::clamp(end, begin, n);
  EnvelopePeak out;
  if (end - begin < 3) return out;
  // The transform runs over the gate padded by kPad samples each side, so a
  // pulse cut by the gate's edge keeps its envelope.
  constexpr int kPad = 128;
  const int lo = std::max(0, begin - kPad), hi = std::min(n, end + kPad);
  const std::vector<double> env = AnalyticEnvelope(samples, lo, hi);
  const int m = static_cast<int>(env.size());
  int best = begin - lo;
  for (int j = begin - lo + 1; j < end - lo; ++j) {
    if (env[j] > env[best]) best = j;
  }
  double delta = 0.0, value = env[best];
  if (best > 0 && best + 1 < m) {
    const double a = env[best - 1], b = env[best], c = env[best + 1];
    const double den = a - 2.0 * b + c;
    if (den < 0.0) {
      delta = 0.5 * (a - c) / den;
      value = b - 0.25 * (a - c) * delta;
    }
  }
  out.index = lo + best + delta;
  out.value = value;
  return out;
}

}  // namespace utcell::welds
