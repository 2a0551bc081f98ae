#pragma once

#include <Eigen/Geometry>
#include <array>
#include <complex>
#include <cstdint>
#include <span>
#include <unordered_map>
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

class DiffractionCache;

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

  /// `X_WTx`, `X_WRx`: transmitter and receiver poses in W; each probe's axis
  /// is its local +Z, pointing from the face into the beam (so the receiver's
  /// points back at the transmitter). Defects are in the transmitter's
  /// beam-plane coordinates. Throws Infeasible("X_WT") if the transmitter's
  /// axis misses the wall or starts behind it, Infeasible("X_WT") past the
  /// critical angle, Infeasible("X_WR") if the receiver is not beyond the wall
  /// facing the transmitter, InvalidArgument
  /// ("defects[i]...") for an invalid defect or one on no prepared plane.
  /// (The error fields keep the names API clients already see: "X_WT" is
  /// X_WTx, "X_WR" is X_WRx.)
  ThroughTransmissionResult Evaluate(
      const Eigen::Isometry3d& X_WTx, const Eigen::Isometry3d& X_WRx,
      std::span<const BeamDefect> defects = {}) const;

  /// Fast path: the same result, with the receiver-face averages (the cost of
  /// Evaluate: radial × angular nodes × MGB terms per arrival) interpolated
  /// in `cache` instead of integrated. Agrees with Evaluate within the
  /// cache's interpolation error (see DiffractionGrid). `cache` must have been
  /// built from this model; it is filled as geometries are met, so it is
  /// per-thread workspace. Throws as Evaluate.
  ThroughTransmissionResult Evaluate(const Eigen::Isometry3d& X_WTx,
                                     const Eigen::Isometry3d& X_WRx,
                                     std::span<const BeamDefect> defects,
                                     DiffractionCache* cache) const;

  /// The receiver-face average of the transmitter's MGB sum (no propagation
  /// phase), by the model's quadrature, for a receiver whose centre lies at
  /// equivalent distance z_eq_mm along the beam and offset_mm off its axis,
  /// with its axis tilted by tilt_rad from the beam axis, in the direction at
  /// azimuth_rad (about the beam axis) from the offset direction. This is the
  /// `diffraction` of Evaluate for that geometry. Never throws (z_eq_mm < 0 is
  /// clamped to 0).
  std::complex<double> FaceAverage(double z_eq_mm, double offset_mm,
                                   double tilt_rad, double azimuth_rad) const;

 private:
  ThroughTransmissionResult EvaluateImpl(const Eigen::Isometry3d& X_WTx,
                                         const Eigen::Isometry3d& X_WRx,
                                         std::span<const BeamDefect> defects,
                                         DiffractionCache* cache) const;
  std::complex<double> FaceAverageAt(double z_eq_mm, const Eigen::Vector3d& d_R,
                                     double s_R, const Eigen::Vector3d& u,
                                     const Eigen::Vector3d& ex,
                                     const Eigen::Vector3d& ey,
                                     const Eigen::Vector3d& rx_x,
                                     const Eigen::Vector3d& rx_y,
                                     bool coaxial_face) const;
  ThroughTransmissionSetup setup_;
  MgbBeam tx_beam_;
  MgbBeam rx_beam_;
  WallTransmission wt_;
  std::vector<ShadowKernel> kernels_;
  std::vector<double> radial_r_,
      radial_w_;  // nodes, weights (w r dr), on the unit disc
  std::vector<double> angle_cos_, angle_sin_;
};

/// Node spacing of the diffraction table. The face average varies on the
/// scale of the beam width in offset (≈ 5 mm at 61 mm for the paper's probe),
/// of λ/a in tilt (the receiver's directivity, first zero near 0.06 rad) and
/// slowly in distance; at these defaults multilinear interpolation stays
/// within about 0.2 % (of the coaxial amplitude) of the quadrature (checked in
/// the tests).
struct DiffractionGrid {
  double z_step_mm = 0.5;
  double offset_step_mm = 0.2;
  double tilt_step_rad = 0.002;
  int azimuth_steps = 24;  ///< over [0, π] (the average is mirror-symmetric)
  /// Beyond these the cache integrates exactly (no table entry).
  double max_offset_mm = 25.0;
  double max_tilt_rad = 0.35;
};

/// Per-job (per-thread) workspace of the fast path: the face average of
/// ThroughTransmissionModel::FaceAverage on a 4-D grid (distance, offset,
/// tilt, azimuth), filled lazily (a node is integrated the first time an
/// interpolation needs it) and interpolated multilinearly. A scan visits few
/// distinct geometries, so few nodes are ever computed. The 16 corners of
/// the grid cells used last are also kept in a small direct-mapped table
/// (64 cells), so that a lookup in a recently used cell reads no hash map;
/// the result is the same to the bit. Not thread-safe.
class DiffractionCache {
 public:
  /// Keeps a pointer to `model`, which must outlive the cache. Throws
  /// InvalidArgument("z_step_mm" / "offset_step_mm" / "tilt_step_rad" /
  /// "azimuth_steps" / "max_offset_mm" / "max_tilt_rad") for non-positive
  /// values (azimuth_steps 1–360).
  explicit DiffractionCache(const ThroughTransmissionModel& model,
                            DiffractionGrid grid = {});

  const ThroughTransmissionModel& model() const { return *model_; }
  const DiffractionGrid& grid() const { return grid_; }
  /// Interpolated face average (arguments as ThroughTransmissionModel::
  /// FaceAverage; azimuth folded into [0, π]).
  std::complex<double> FaceAverage(double z_eq_mm, double offset_mm,
                                   double tilt_rad, double azimuth_rad);
  /// Table nodes integrated so far, and lookups outside the table.
  std::size_t nodes_computed() const { return nodes_.size(); }
  std::uint64_t exact_fallbacks() const { return fallbacks_; }

 private:
  std::complex<double> Node(std::int64_t iz, std::int64_t ir, std::int64_t it,
                            std::int64_t ia);
  // A grid cell's corners, those looked up so far (bit c of `filled`).
  struct CellCorners {
    std::array<std::int64_t, 4> base{-1, -1, -1, -1};
    std::uint32_t filled = 0;
    std::array<std::complex<double>, 16> value{};
  };
  static constexpr std::size_t kCellSlots = 64;
  const ThroughTransmissionModel* model_;
  DiffractionGrid grid_;
  std::unordered_map<std::uint64_t, std::complex<double>> nodes_;
  std::vector<CellCorners> cells_;
  std::uint64_t fallbacks_ = 0;
};

}  // namespace utcell::ultrasound
