#include "engine/ultrasound/through_transmission.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"

namespace utcell::ultrasound {
namespace {

using cd = std::complex<double>;
constexpr double kPi = 3.14159265358979323846;

// Gauss–Legendre nodes and weights on [−1, 1] by Newton iteration on P_n.
void GaussLegendre(int n, std::vector<double>& x, std::vector<double>& w) {
  x.resize(n);
  w.resize(n);
  for (int i = 0; i < n; ++i) {
    double z = std::cos(kPi * (i + 0.75) / (n + 0.5));
    double dp = 1.0;
    for (int iter = 0; iter < 100; ++iter) {
      double p0 = 1.0, p1 = z;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2.0 * k - 1.0) * z * p1 - (k - 1.0) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      if (n == 1) p0 = 1.0, p1 = z;
      dp = n * (z * p1 - p0) / (z * z - 1.0);
      const double dz = p1 / dp;
      z -= dz;
      if (std::abs(dz) < 1e-15) break;
    }
    x[i] = z;
    w[i] = 2.0 / ((1.0 - z * z) * dp * dp);
  }
}

// Splits a nominal path length measured from one probe into water/wall/water
// segments.
std::array<PathSegment, 3> Segments(const Material* water, const Material* wall,
                                    double near_water_mm, double thickness_mm,
                                    double distance_mm) {
  const double first = std::min(distance_mm, near_water_mm);
  const double inside =
      std::clamp(distance_mm - near_water_mm, 0.0, thickness_mm);
  const double beyond =
      std::max(distance_mm - near_water_mm - thickness_mm, 0.0);
  return {{{water, first}, {wall, inside}, {water, beyond}}};
}

}  // namespace

ThroughTransmissionModel::ThroughTransmissionModel(
    ThroughTransmissionSetup setup)
    : setup_(std::move(setup)),
      tx_beam_(setup_.transmitter, setup_.water, setup_.mgb_set),
      rx_beam_(setup_.receiver, setup_.water, setup_.mgb_set) {
  ValidateMaterial(setup_.wall.material);
  const WallSpec& wall = setup_.wall;
  if (!(wall.thickness_mm > 0.0) || !std::isfinite(wall.thickness_mm)) {
    std::ostringstream msg;
    msg << "wall.thickness_mm = " << wall.thickness_mm << " must be > 0";
    throw InvalidArgument("wall.thickness_mm", msg.str());
  }
  if (!wall.n_W.allFinite() || std::abs(wall.n_W.norm() - 1.0) > 1e-6 ||
      !wall.p_W_entry.allFinite()) {
    throw InvalidArgument("wall.n_W",
                          "wall normal must be a finite unit vector");
  }
  RequireInRange(setup_.reverberations, 0, kMaxArrivals - 1, "reverberations");
  RequireInRange(setup_.radial_nodes, 1, 32, "radial_nodes");
  RequireInRange(setup_.angular_nodes, 1, 128, "angular_nodes");
  wt_ = ComputeWallTransmission(setup_.water, wall.material,
                                setup_.transmitter.frequency_mhz);

  // Receiver-face quadrature on the unit disc: ∫0^1 ∫ f r dr dφ.
  std::vector<double> x, w;
  GaussLegendre(setup_.radial_nodes, x, w);
  for (int i = 0; i < setup_.radial_nodes; ++i) {
    const double r = 0.5 * (x[i] + 1.0);
    radial_r_.push_back(r);
    radial_w_.push_back(0.5 * w[i] * r);
  }
  for (int j = 0; j < setup_.angular_nodes; ++j) {
    const double phi = 2.0 * kPi * (j + 0.5) / setup_.angular_nodes;
    angle_cos_.push_back(std::cos(phi));
    angle_sin_.push_back(std::sin(phi));
  }

  const double z1 = setup_.nominal_water_path_tx_mm;
  const double z2 = setup_.nominal_water_path_rx_mm;
  if (!(z1 >= 0.0) || !(z2 >= 0.0)) {
    throw InvalidArgument("nominal_water_path_tx_mm",
                          "nominal water paths must be >= 0 mm");
  }
  const double total = z1 + wall.thickness_mm + z2;
  for (std::size_t i = 0; i < setup_.defect_planes_mm.size(); ++i) {
    const double z = setup_.defect_planes_mm[i];
    if (!(z > 0.0 && z < total)) {
      std::ostringstream msg;
      msg << "defect_planes_mm[" << i << "] = " << z
          << " mm must lie between the probes (0, " << total << ") mm";
      throw InvalidArgument("defect_planes_mm[" + std::to_string(i) + "]",
                            msg.str());
    }
    const auto tx_path =
        Segments(&setup_.water, &wall.material, z1, wall.thickness_mm, z);
    const auto rx_path = Segments(&setup_.water, &wall.material, z2,
                                  wall.thickness_mm, total - z);
    kernels_.emplace_back(tx_beam_, tx_beam_.PlaneAfter(tx_path),
                          rx_beam_.PlaneAfter(rx_path), z,
                          setup_.kernel_options);
  }
}

double ThroughTransmissionModel::NominalTimeOfFlightUs() const {
  return TimeOfFlightUs(
      {setup_.nominal_water_path_tx_mm, setup_.wall.thickness_mm,
       setup_.nominal_water_path_rx_mm},
      setup_.water, setup_.wall.material);
}

std::complex<double> ThroughTransmissionModel::FaceAverageAt(
    double z_eq_mm, const Eigen::Vector3d& d_R, double s_R,
    const Eigen::Vector3d& u, const Eigen::Vector3d& ex,
    const Eigen::Vector3d& ey, const Eigen::Vector3d& rx_x,
    const Eigen::Vector3d& rx_y, bool coaxial_face) const {
  // Mean of the transmitter's field over the receiver face.
  const double k = tx_beam_.wavenumber_per_mm();
  const double a_rx = 0.5 * setup_.receiver.element_diameter_mm;
  cd sum = 0.0;
  double weight = 0.0;
  const BeamPlane centre_plane =
      tx_beam_.PlaneAtEquivalent(std::max(z_eq_mm, 0.0), 0.0);
  for (std::size_t i = 0; i < radial_r_.size(); ++i) {
    const double r = a_rx * radial_r_[i];
    for (std::size_t j = 0; j < angle_cos_.size(); ++j) {
      const Eigen::Vector3d q =
          d_R + r * (angle_cos_[j] * rx_x + angle_sin_[j] * rx_y);
      const double x = q.dot(ex), y = q.dot(ey);
      const double r2 = x * x + y * y;
      cd value;
      if (coaxial_face) {
        value = MgbBeam::Sum(centre_plane, r2);
      } else {
        const double ds = q.dot(u) - s_R;
        const BeamPlane plane =
            tx_beam_.PlaneAtEquivalent(std::max(z_eq_mm + ds, 0.0), 0.0);
        value = MgbBeam::Sum(plane, r2) * std::polar(1.0, k * ds);
      }
      sum += radial_w_[i] * value;
      weight += radial_w_[i];
    }
  }
  return sum / weight;
}

std::complex<double> ThroughTransmissionModel::FaceAverage(
    double z_eq_mm, double offset_mm, double tilt_rad,
    double azimuth_rad) const {
  const double st = std::sin(tilt_rad), ct = std::cos(tilt_rad);
  const double sa = std::sin(azimuth_rad), ca = std::cos(azimuth_rad);
  const Eigen::Vector3d u = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d w(-st * ca, -st * sa, -ct);
  const Eigen::Vector3d rx_x(ct * ca, ct * sa, -st);
  const Eigen::Vector3d rx_y = w.cross(rx_x);
  return FaceAverageAt(z_eq_mm, Eigen::Vector3d(offset_mm, 0.0, 0.0), 0.0, u,
                       Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(), rx_x,
                       rx_y, std::abs(w.dot(u) + 1.0) < 1e-12);
}

ThroughTransmissionResult ThroughTransmissionModel::Evaluate(
    const Eigen::Isometry3d& X_WTx, const Eigen::Isometry3d& X_WRx,
    std::span<const BeamDefect> defects) const {
  return EvaluateImpl(X_WTx, X_WRx, defects, nullptr);
}

ThroughTransmissionResult ThroughTransmissionModel::Evaluate(
    const Eigen::Isometry3d& X_WTx, const Eigen::Isometry3d& X_WRx,
    std::span<const BeamDefect> defects, DiffractionCache* cache) const {
  if (cache == nullptr || &cache->model() != this) {
    throw InvalidArgument(
        "cache", "the diffraction cache must be built from this model");
  }
  return EvaluateImpl(X_WTx, X_WRx, defects, cache);
}

ThroughTransmissionResult ThroughTransmissionModel::EvaluateImpl(
    const Eigen::Isometry3d& X_WTx, const Eigen::Isometry3d& X_WRx,
    std::span<const BeamDefect> defects, DiffractionCache* cache) const {
  ThroughTransmissionResult out;
  const WallSpec& wall = setup_.wall;
  const double cw = setup_.water.velocity_mm_per_us();
  const double cm = wall.material.velocity_mm_per_us();
  const Eigen::Vector3d p_WTx = X_WTx.translation();
  const Eigen::Vector3d u = X_WTx.linear().col(2).normalized();
  const Eigen::Vector3d ex = X_WTx.linear().col(0).normalized();
  const Eigen::Vector3d ey = u.cross(ex);

  // Entry: the transmitter axis meets the wall's entry face.
  const double cos1 = u.dot(wall.n_W);
  if (!(cos1 > 1e-6)) {
    throw Infeasible("X_WT",
                     "the transmitter axis does not point into the wall");
  }
  const double z1 = wall.n_W.dot(wall.p_W_entry - p_WTx) / cos1;
  if (!(z1 >= 0.0)) {
    std::ostringstream msg;
    msg << "the transmitter face lies " << -z1
        << " mm inside or behind the wall; move it to the water side";
    throw Infeasible("X_WT", msg.str());
  }
  const double sin1 = std::sqrt(std::max(0.0, 1.0 - cos1 * cos1));
  const double sin2 = sin1 * cm / cw;
  if (sin2 >= 1.0) {
    std::ostringstream msg;
    msg << "incidence " << std::acos(cos1) * 180.0 / kPi
        << " deg is past the critical angle; align the probe with the wall "
           "normal";
    throw Infeasible("X_WT", msg.str());
  }
  const double cos2 = std::sqrt(1.0 - sin2 * sin2);
  const double wall_path = wall.thickness_mm / cos2;
  const Eigen::Vector3d v = (cm / cw) * (u - cos1 * wall.n_W) + cos2 * wall.n_W;
  const Eigen::Vector3d p_exit = p_WTx + z1 * u + wall_path * v;

  // Receiver side: the beam continues along u from the exit point.
  const Eigen::Vector3d p_WRx = X_WRx.translation();
  const Eigen::Vector3d w = X_WRx.linear().col(2).normalized();
  const Eigen::Vector3d rx_x = X_WRx.linear().col(0).normalized();
  const Eigen::Vector3d rx_y = w.cross(rx_x);
  const Eigen::Vector3d d_R = p_WRx - p_exit;
  const double s_R = d_R.dot(u);
  if (!(s_R > 0.0) || !(w.dot(u) < 0.0) ||
      wall.n_W.dot(p_WRx - wall.p_W_entry) < wall.thickness_mm) {
    throw Infeasible(
        "X_WR",
        "the receiver must lie beyond the wall, facing the transmitter");
  }

  out.water_path_tx_mm = z1;
  out.wall_path_mm = wall_path;
  out.water_path_rx_mm = s_R;
  out.incidence_angle_rad = std::atan2(sin1, cos1);
  out.lateral_offset_mm = (d_R - s_R * u).norm();
  out.tilt_rad = std::acos(std::clamp(-w.dot(u), -1.0, 1.0));
  out.time_of_flight_us = (z1 + s_R) / cw + wall_path / cm;
  out.transmission = wt_.product;
  out.attenuation = std::exp(-wt_.water_np_per_mm * (z1 + s_R) -
                             wt_.wall_np_per_mm * wall_path);

  const double z_eq = z1 + (cm / cw) * wall_path + s_R;
  const bool coaxial_face = std::abs(w.dot(u) + 1.0) < 1e-12;

  // Fast path: offset, tilt and the tilt's azimuth from the offset direction.
  double offset = 0.0, azimuth = 0.0;
  if (cache != nullptr) {
    const Eigen::Vector3d lateral = d_R - s_R * u;
    offset = lateral.norm();
    const Eigen::Vector3d e_r =
        offset > 1e-12 ? Eigen::Vector3d(lateral / offset) : ex;
    const Eigen::Vector3d t = -(w - w.dot(u) * u);
    azimuth =
        t.norm() > 1e-15 ? std::atan2(e_r.cross(t).norm(), e_r.dot(t)) : 0.0;
  }
  // Mean of the transmitter's field over the receiver face, at an extra
  // equivalent distance (reverberations travel 2 L more inside the wall).
  auto face_average = [&](double extra_mm) {
    if (cache != nullptr) {
      return cache->FaceAverage(z_eq + extra_mm, offset, out.tilt_rad, azimuth);
    }
    return FaceAverageAt(z_eq + extra_mm, d_R, s_R, u, ex, ey, rx_x, rx_y,
                         coaxial_face);
  };
  out.diffraction = face_average(0.0);
  if (cache != nullptr) {
    const double coaxial = std::abs(cache->FaceAverage(z_eq, 0.0, 0.0, 0.0));
    out.misalignment =
        coaxial > 0.0 ? std::abs(out.diffraction) / coaxial : 0.0;
  } else {
    // Coaxial receiver at the same distance: radial quadrature only.
    const double a_rx = 0.5 * setup_.receiver.element_diameter_mm;
    const BeamPlane plane = tx_beam_.PlaneAtEquivalent(z_eq, 0.0);
    cd sum = 0.0;
    double weight = 0.0;
    for (std::size_t i = 0; i < radial_r_.size(); ++i) {
      const double r = a_rx * radial_r_[i];
      sum += radial_w_[i] * MgbBeam::Sum(plane, r * r);
      weight += radial_w_[i];
    }
    const double coaxial = std::abs(sum / weight);
    out.misalignment =
        coaxial > 0.0 ? std::abs(out.diffraction) / coaxial : 0.0;
  }

  cd shadow = 1.0;
  for (std::size_t i = 0; i < defects.size(); ++i) {
    const BeamDefect& defect = defects[i];
    auto field_name = [i] { return "defects[" + std::to_string(i) + "]"; };
    try {
      ValidateBeamDefect(defect);
    } catch (const InvalidArgument& e) {
      throw InvalidArgument(field_name() + "." + e.field(), e.what());
    }
    const ShadowKernel* best = nullptr;
    for (const ShadowKernel& kernel : kernels_) {
      if (best == nullptr || std::abs(kernel.z_mm() - defect.z_mm) <
                                 std::abs(best->z_mm() - defect.z_mm)) {
        best = &kernel;
      }
    }
    if (best == nullptr || std::abs(best->z_mm() - defect.z_mm) >
                               setup_.defect_plane_tolerance_mm) {
      const std::string field = field_name();
      std::ostringstream msg;
      msg << field << ".z_mm = " << defect.z_mm
          << " mm is on no prepared defect plane; add it to defect_planes_mm";
      throw InvalidArgument(field + ".z_mm", msg.str());
    }
    shadow *= best->ShadowFactor(defect);
  }
  out.shadow = shadow;

  const double amplitude = out.transmission * out.attenuation;
  out.arrival_count = 1 + setup_.reverberations;
  const double round_trip_us = 2.0 * wall_path / cm;
  const double per_trip = wt_.r_inner * wt_.r_inner *
                          std::exp(-2.0 * wt_.wall_np_per_mm * wall_path);
  double echo = 1.0;
  for (int n = 0; n < out.arrival_count; ++n) {
    const cd diffraction = n == 0
                               ? out.diffraction
                               : face_average(2.0 * n * (cm / cw) * wall_path);
    out.arrivals[n].time_us = out.time_of_flight_us + n * round_trip_us;
    out.arrivals[n].amplitude = amplitude * echo * diffraction * shadow;
    echo *= per_trip;
  }
  return out;
}

DiffractionCache::DiffractionCache(const ThroughTransmissionModel& model,
                                   DiffractionGrid grid)
    : model_(&model), grid_(grid), cells_(kCellSlots) {
  auto positive = [](const char* field, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) {
      std::ostringstream msg;
      msg << field << " = " << v << " must be a finite number > 0";
      throw InvalidArgument(field, msg.str());
    }
  };
  positive("z_step_mm", grid_.z_step_mm);
  positive("offset_step_mm", grid_.offset_step_mm);
  positive("tilt_step_rad", grid_.tilt_step_rad);
  positive("max_offset_mm", grid_.max_offset_mm);
  positive("max_tilt_rad", grid_.max_tilt_rad);
  RequireInRange(grid_.azimuth_steps, 1, 360, "azimuth_steps");
  if (grid_.max_offset_mm / grid_.offset_step_mm > 4000.0 ||
      grid_.max_tilt_rad / grid_.tilt_step_rad > 4000.0) {
    throw InvalidArgument("offset_step_mm",
                          "the diffraction grid needs fewer than 4000 nodes "
                          "per axis; use larger steps");
  }
}

std::complex<double> DiffractionCache::Node(std::int64_t iz, std::int64_t ir,
                                            std::int64_t it, std::int64_t ia) {
  if (ir == 0 || it == 0) ia = 0;  // the average does not depend on azimuth
  const std::uint64_t key = (static_cast<std::uint64_t>(iz) << 40) |
                            (static_cast<std::uint64_t>(ir) << 28) |
                            (static_cast<std::uint64_t>(it) << 16) |
                            static_cast<std::uint64_t>(ia);
  const auto found = nodes_.find(key);
  if (found != nodes_.end()) return found->second;
  const double da = kPi / grid_.azimuth_steps;
  const cd value =
      model_->FaceAverage(static_cast<double>(iz) * grid_.z_step_mm,
                          static_cast<double>(ir) * grid_.offset_step_mm,
                          static_cast<double>(it) * grid_.tilt_step_rad,
                          static_cast<double>(ia) * da);
  nodes_.emplace(key, value);
  return value;
}

std::complex<double> DiffractionCache::FaceAverage(double z_eq_mm,
                                                   double offset_mm,
                                                   double tilt_rad,
                                                   double azimuth_rad) {
  double a = std::fmod(std::abs(azimuth_rad), 2.0 * kPi);
  if (a > kPi) a = 2.0 * kPi - a;
  z_eq_mm = std::max(z_eq_mm, 0.0);
  offset_mm = std::abs(offset_mm);
  tilt_rad = std::abs(tilt_rad);
  if (offset_mm > grid_.max_offset_mm || tilt_rad > grid_.max_tilt_rad ||
      z_eq_mm / grid_.z_step_mm > 1e6 || !std::isfinite(a)) {
    ++fallbacks_;
    return model_->FaceAverage(z_eq_mm, offset_mm, tilt_rad, a);
  }
  const double xs[4] = {
      z_eq_mm / grid_.z_step_mm, offset_mm / grid_.offset_step_mm,
      tilt_rad / grid_.tilt_step_rad, a / (kPi / grid_.azimuth_steps)};
  std::array<std::int64_t, 4> i0;
  double f[4];
  for (int d = 0; d < 4; ++d) {
    i0[d] = static_cast<std::int64_t>(std::floor(xs[d]));
    f[d] = xs[d] - static_cast<double>(i0[d]);
  }
  std::uint64_t h = 0;
  for (int d = 0; d < 4; ++d) {
    h = (h ^ static_cast<std::uint64_t>(i0[d])) * 0x9e3779b97f4a7c15ULL;
  }
  CellCorners& cell = cells_[(h >> 58) % kCellSlots];
  if (cell.base[0] != i0[0] || cell.base[1] != i0[1] || cell.base[2] != i0[2] ||
      cell.base[3] != i0[3]) {
    cell.base = i0;
    cell.filled = 0;
  }
  // Corner weights ((g0 · g1) · g2) · g3, bit c of the corner index picking
  // f (1) or 1 − f (0) along dimension c: the products are shared.
  double w[16];
  w[0] = 1.0 - f[0];
  w[1] = f[0];
  int n = 2;
  for (int d = 1; d < 4; ++d) {
    const double lo = 1.0 - f[d], up = f[d];
    for (int c = 0; c < n; ++c) {
      w[n + c] = w[c] * up;
      w[c] *= lo;
    }
    n *= 2;
  }
  constexpr double kNegligible = 1e-12;
  cd sum = 0.0;
  for (int corner = 0; corner < 16; ++corner) {
    if (w[corner] < kNegligible) continue;
    if (!((cell.filled >> corner) & 1u)) {
      cell.value[corner] =
          Node(i0[0] + (corner & 1), i0[1] + ((corner >> 1) & 1),
               i0[2] + ((corner >> 2) & 1), i0[3] + ((corner >> 3) & 1));
      cell.filled |= 1u << corner;
    }
    sum += w[corner] * cell.value[corner];
  }
  return sum;
}

}  // namespace utcell::ultrasound
