#pragma once

#include <Eigen/Geometry>
#include <array>
#include <complex>
#include <span>
#include <vector>

#include "engine/ultrasound/beam.h"
#include "engine/ultrasound/materials.h"
#include "engine/ultrasound/shadow.h"
#include "engine/ultrasound/transmission.h"

namespace utcell::ultrasound {

/// A plane-parallel wall immersed in the coupling water, in frame W.
struct WallSpec {
  Eigen::Vector3d p_W_entry =
      Eigen::Vector3d::Zero();  // a point on the entry face
  Eigen::Vector3d n_W =
      Eigen::Vector3d::UnitZ();  // entry-face normal, into the wall
  double thickness_mm = 10.0;
  Material material;
};

/// Fixed description of a through-transmission job (the model; one per job).
struct ThroughTransmissionSetup {
  Probe transmitter;
  Probe receiver;
  double fractional_bandwidth =
      0.6;  // of the transmitter's pulse (see pulse.h)
  Material water;
  WallSpec wall;
  MgbSet mgb_set = MgbSet::k15;
  int reverberations = 2;  // echoes after the direct pulse, 0..kMaxArrivals−1
  int radial_nodes = 8;    // Gauss–Legendre nodes over the receiver radius
  int angular_nodes = 16;  // uniform nodes around the receiver face
  /// Nominal geometry, for the shadow kernels: water paths along the
  /// transmitter axis.
  double nominal_water_path_tx_mm = 61.0;
  double nominal_water_path_rx_mm = 61.0;
  /// Distances z_mm (along the beam, from the transmitter face, nominal
  /// geometry) of the planes where defects can lie; a kernel is precomputed for
  /// each.
  std::vector<double> defect_planes_mm;
  /// A defect is matched to the nearest prepared plane within this distance.
  double defect_plane_tolerance_mm = 2.0;
  ShadowKernelOptions kernel_options;
};

inline constexpr int kMaxArrivals = 8;

/// One pulse arriving at the receiver: time (µs after the transmitter fires)
/// and complex amplitude relative to a unit plane wave at the transmitter face
/// (phase = the pulse's carrier phase beyond the plane-wave delay).
struct Arrival {
  double time_us = 0.0;
  std::complex<double> amplitude = 0.0;
};

/// Everything the forward model finds for one pair of poses.
struct ThroughTransmissionResult {
  double water_path_tx_mm = 0.0;  // transmitter face → wall, along its axis
  double wall_path_mm = 0.0;      // inside the wall along the refracted ray
  double water_path_rx_mm = 0.0;  // wall → receiver centre, along the beam axis
  double incidence_angle_rad = 0.0;
  double lateral_offset_mm = 0.0;  // receiver centre from the beam axis
  double tilt_rad = 0.0;  // between the receiver axis and the beam axis
  double time_of_flight_us = 0.0;  // direct pulse, along the axis
  double transmission = 0.0;       // T12 · T21
  double attenuation = 0.0;        // water and wall, amplitude factor
  std::complex<double> diffraction =
      0.0;                    // mean of the MGB field over the face
  double misalignment = 1.0;  // |diffraction| / |same for a coaxial receiver|
  std::complex<double> shadow = 1.0;  // product of the defects' shadow factors
  int arrival_count = 0;
  std::array<Arrival, kMaxArrivals> arrivals{};
  std::span<const Arrival> arrival_span() const {
    return {arrivals.data(), static_cast<std::size_t>(arrival_count)};
  }
};

/// The through-transmission forward model: water paths on both sides, interface
/// transmission, attenuation at the centre frequency, reverberation in the
/// wall, MGB diffraction averaged over the receiver face (which also yields the
/// loss from lateral offset and tilt), and defect shadowing. Paraxial,
/// normal-incidence coefficients; the wall refracts the axis by Snell's law
/// (small angles). Narrow-band: all factors at the transmitter's centre
/// frequency. Constructed once per job; Evaluate allocates nothing and may be
/// called from several threads.
class ThroughTransmissionModel {
 public:
  /// Throws InvalidArgument for invalid probes, materials, wall (thickness_mm >
  /// 0, unit normal), node counts (radial 1–32, angular 1–128), reverberations,
  /// or defect planes (outside the nominal path); Infeasible from the kernel
  /// construction.
  explicit ThroughTransmissionModel(ThroughTransmissionSetup setup);

  const ThroughTransmissionSetup& setup() const { return setup_; }
  const MgbBeam& transmitter_beam() const { return tx_beam_; }
  const WallTransmission& wall_transmission() const { return wt_; }
  std::span<const ShadowKernel> kernels() const { return kernels_; }
  /// Time of flight of the nominal geometry (for the digitizer's start delay),
  /// µs.
  double NominalTimeOfFlightUs() const;

  /// `X_WT`, `X_WR`: transmitter and receiver poses in W; each probe's axis is
  /// its local +Z, pointing from the face into the beam (so the receiver's
  /// points back at the transmitter). Defects are in the transmitter's
  /// beam-plane coordinates. Throws Infeasible("X_WT") if the transmitter's
  /// axis misses the wall or starts behind it, Infeasible("X_WT") past the
  /// critical angle, Infeasible("X_WR") if the receiver is not beyond the wall
  /// facing the transmitter, InvalidArgument
  /// ("defects[i]...") for an invalid defect or one on no prepared plane.
  ThroughTransmissionResult Evaluate(
      const Eigen::Isometry3d& X_WT, const Eigen::Isometry3d& X_WR,
      std::span<const BeamDefect> defects = {}) const;

 private:
  ThroughTransmissionSetup setup_;
  MgbBeam tx_beam_;
  MgbBeam rx_beam_;
  WallTransmission wt_;
  std::vector<ShadowKernel> kernels_;
  std::vector<double> radial_r_,
      radial_w_;  // nodes, weights (w r dr), on the unit disc
  std::vector<double> angle_cos_, angle_sin_;
};

}  // namespace utcell::ultrasound
