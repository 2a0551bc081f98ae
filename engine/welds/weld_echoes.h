#pragma once

// Pulse-echo A-scan arrivals of an angle-beam probe on a welded wall: the
// refracted beam traced as straight legs between the wall's outer and inner
// surfaces (cylinders, planes, an elbow's torus; the pipe's curvature along the
// beam changes where the legs meet the surfaces and at what angle; the skips
// are half skip at the inner surface, full skip back at the outer), each bounce
// multiplying by the stress-free surface's reflection coefficient; each
// scatterer element seen from each leg in that leg's beam coordinates with the
// astigmatic MGB beam of angle_beam.h; root and cap notches as corner traps;
// grain scatter.

#include <Eigen/Core>
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

#include "engine/ultrasound/angle_beam.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/through_transmission.h"
#include "engine/welds/weld_part.h"

namespace utcell::welds {

/// The wall the beam travels in: a flat plate (calibration block), a
/// cylinder shell or an elbow weld's wall (straight pipe, torus, outlet:
/// elbow_wall.h, its surfaces met by ElbowRayToSurface).
struct Wall {
  bool flat = false;
  bool elbow = false;
  WallCylinder cylinder;  // flat == false, elbow == false
  ElbowWall elbow_wall;   // elbow == true
  Eigen::Vector3d plane_point = Eigen::Vector3d::Zero();    // outer surface
  Eigen::Vector3d plane_normal = Eigen::Vector3d::UnitZ();  // inward
  double thickness_mm = 0.0;
};

Wall WallOf(const WeldGeometry& geometry);

/// One straight leg of the beam axis in the wall.
struct BeamLeg {
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Vector3d dir = Eigen::Vector3d::Zero();  // unit
  Eigen::Vector3d ex = Eigen::Vector3d::Zero();   // in-plane lateral, unit
  Eigen::Vector3d ey = Eigen::Vector3d::Zero();   // out-of-plane, unit
  double path_before_mm = 0.0;  // sound path in the solid before the leg
  double length_mm = 0.0;
  std::complex<double> bounces = 1.0;  // reflections before the leg
  /// Where the leg ends: 1 the inner surface, 2 the outer; the surface normal
  /// there (pointing into the wall) and the angle of incidence.
  int ends_on = 0;
  Eigen::Vector3d end_normal = Eigen::Vector3d::Zero();
  double end_incidence_rad = 0.0;
};

inline constexpr int kMaxLegs = 4;
struct BeamPath {
  int legs = 0;
  BeamLeg leg[kMaxLegs];
};

/// Traces `legs` legs (1 = direct to the half skip, 2 = to the full skip, …)
/// from `exit_point` on the outer surface, `dir` the refracted axis (unit,
/// pointing into the wall). A leg that misses the inner surface (a chord of
/// the outer cylinder) ends the path. The bounce factors use `beam`'s solid
/// and mode.
BeamPath TraceBeam(const Wall& wall, const ultrasound::AngleBeam& beam,
                   const Eigen::Vector3d& exit_point,
                   const Eigen::Vector3d& dir, int legs);

/// The probe's pose on the weld: exit point at weld coordinates (s, y) on the
/// outer surface, the beam pointing across the weld towards −side·y (side +1:
/// the probe on the +y side looking at the weld), refracted into the wall.
struct ProbePose {
  double s_mm = 0.0;
  double y_mm = 0.0;
  int side = 1;
};

struct EchoOptions {
  int legs = 2;  // up to the full skip
  /// Grain scatter: rms level relative to the echo of a 2.4 mm side-drilled
  /// hole at the same sound path on the beam axis (dB, ≤ 0; −inf: none), and
  /// the seed of the part's grain (fixed per part: the same place gives the
  /// same grain echoes).
  double grain_db = -40.0;
  std::uint64_t grain_seed = 1;
  /// Scatterers farther from the leg's axis than this many beam radii
  /// (far-field −6 dB half widths, at least the element's radius) are skipped.
  double cull_beam_radii = 6.0;
};

/// Per-job model: fixed description plus precomputed beam planes.
class EchoModel {
 public:
  /// Throws InvalidArgument("options.legs") unless 1 <= legs <= kMaxLegs,
  /// ("options.grain_db") unless grain_db <= 0 (or −inf).
  EchoModel(const Wall& wall, const ultrasound::AngleBeam& beam,
            std::vector<Scatterer> scatterers, const EchoOptions& options);

  const ultrasound::AngleBeam& beam() const { return beam_; }
  const Wall& wall() const { return wall_; }
  const EchoOptions& options() const { return options_; }

  /// The refracted axis direction at a surface point with inward normal n for
  /// a beam heading along the surface direction `across` (unit, tangent).
  Eigen::Vector3d RefractedDirection(const Eigen::Vector3d& normal,
                                     const Eigen::Vector3d& across) const;

  /// Arrivals (time after the pulser fires, complex amplitude relative to the
  /// unit reference) for the probe exiting at `exit_point`; `out` is cleared
  /// first. `grain_key` selects nothing random but the grain's place hash (the
  /// exit point itself); deterministic.
  void Arrivals(const Eigen::Vector3d& exit_point,
                const Eigen::Vector3d& normal, const Eigen::Vector3d& across,
                std::vector<ultrasound::Arrival>* out) const;

  /// Round-trip time (µs) of sound path z (mm) in the solid, wedge included.
  double TimeOfPath(double path_mm) const;
  /// The sound path (mm) of a round-trip time.
  double PathOfTime(double time_us) const;

 private:
  void AddScatterers(const BeamLeg& leg,
                     std::vector<ultrasound::Arrival>* out) const;
  void AddGrain(const BeamPath& path,
                std::vector<ultrasound::Arrival>* out) const;
  ultrasound::AngleBeamPlane PlaneAt(double z_mm) const;

  Wall wall_;
  ultrasound::AngleBeam beam_;
  std::vector<Scatterer> scatterers_;
  EchoOptions options_;
  double plane_step_mm_ = 0.25;
  std::vector<ultrasound::AngleBeamPlane> planes_;
  std::vector<double> grain_sdh_;  // |2.4 mm SDH echo| at the planes' paths
  double loss_wedge_ = 1.0;        // exp(−2 α_w D_w)
};

/// The probe pose's exit point, inward normal and across-weld direction (the
/// sweep's, −side·offset_dir; on an elbow weld's torus the surface direction
/// normal to the weld line's tangent at s).
struct PoseFrame {
  Eigen::Vector3d exit_point;
  Eigen::Vector3d normal;
  Eigen::Vector3d across;
};
PoseFrame PoseOnWeld(const WeldGeometry& geometry, const ProbePose& pose);

// ---------------------------------------------------------------------------
// DAC calibration on side-drilled holes of a flat calibration block.

struct CalibrationBlock {
  double thickness_mm = 60.0;
  double hole_diameter_mm = 2.4;  // ASME V 3/32"
  double hole_length_mm = 40.0;
  std::vector<double> hole_depths_mm = {10.0, 20.0, 30.0, 40.0, 50.0};
};

struct DacPoint {
  double depth_mm = 0.0;
  double sound_path_mm = 0.0;   // to the hole's centre
  double time_us = 0.0;         // of the peak, from the digitised A-scan
  double peak_offset_mm = 0.0;  // exit point behind the hole that peaks it
  double amplitude = 0.0;       // digitised peak, in reference units
  /// The middle of the −6 dB echo dynamic (probe offsets where the hole's
  /// echo is at least half its peak) and the echo's time there: what Locate
  /// uses (a point reflector's echo dynamic is skewed by the beam's decay
  /// with distance; its middle is not).
  double centre_offset_mm = 0.0;
  double centre_time_us = 0.0;
  double reflection_horizontal_mm = 0.0;  // the echo's point from the exit
  double reflection_depth_mm = 0.0;
  /// The model's peak over the same probe positions: the largest
  /// |AngleBeam::InfiniteSdhEcho| (the hole at path z, lateral x of the beam
  /// axis) and where it is.
  double model_amplitude = 0.0;
  double model_offset_mm = 0.0;
  int peak_counts = 0;
};

/// A distance–amplitude curve: amplitude (reference units) against the
/// round-trip time, log-linear between points, flat-extended at the ends
/// (its slope of the first/last pair continued).
struct DacCurve {
  std::vector<DacPoint> points;
  double reference_gain_db = 0.0;  // gain that puts the largest point at 80 %
  double zero_time_us = 0.0;       // the wedge's round trip (sound path 0)
  /// Where the beam actually is at time t: the horizontal distance from the
  /// exit point and the (unfolded) depth, piecewise linear in t through the
  /// exit point at zero_time_us and the holes' reflection points at their
  /// peaks (the hole's surface facing the probe that peaked it: its centre
  /// less the radius along the nominal refracted angle), the last piece
  /// extended.
  struct Reach {
    double horizontal_mm = 0.0;
    double depth_mm = 0.0;
  };
  Reach Locate(double time_us) const;
  /// The curve's amplitude at time t (µs).
  double AmplitudeAt(double time_us) const;
  /// TCG: the gain (dB) that brings the curve to 80 % of full scale at t.
  double TcgGainDb(double time_us, double full_scale_fraction = 0.8) const;
};

/// Calibrates as an inspector does: for each hole the probe is moved along
/// the block (0.2 mm steps, ±8 mm about the nominal position) and the
/// largest gated peak of the digitised A-scan (settings: noise, 12-bit,
/// `settings.gain_db` ignored — the gain is set so the largest hole peaks at
/// 80 % of full scale) is kept. Throws InvalidArgument("block.<member>") for
/// holes outside the block or a hole deeper than the record reaches
/// ("settings.record_length_us").
DacCurve CalibrateDac(const ultrasound::AngleBeam& beam,
                      const CalibrationBlock& block,
                      const ultrasound::AscanSettings& settings);

/// The −6 dB extent of an echo dynamic: amplitudes `a` at increasing
/// positions `x`, the peak's index, and where a falls to half the peak on each
/// side (linear interpolation; the end positions when it does not).
struct SixDbExtent {
  int peak = 0;
  double lo = 0.0;
  double hi = 0.0;
  double mid() const { return 0.5 * (lo + hi); }
};
SixDbExtent FindSixDbExtent(std::span<const double> x,
                            std::span<const double> a);
/// Linear interpolation of v over increasing x at position `at` (clamped).
double InterpolateAt(std::span<const double> x, std::span<const double> v,
                     double at);

/// The peak of the analytic envelope of samples [begin, end): a 63-tap
/// Hamming-windowed Hilbert transformer gives the quadrature, the envelope's
/// maximum is refined by a parabola through its three samples. Returns the
/// fractional sample index and the envelope there.
struct EnvelopePeak {
  double index = 0.0;
  double value = 0.0;
};
EnvelopePeak FindEnvelopePeak(std::span<const std::int16_t> samples, int begin,
                              int end);

}  // namespace utcell::welds
