#include "hw/emulated_ultrasound.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"
#include "hw/noise.h"

namespace utcell::hw {
namespace {

Eigen::Isometry3d Tool(const kinematics::OpwModel& model,
                       const Eigen::Isometry3d& X_WB,
                       const Eigen::Isometry3d& X_FT, const Joints& q) {
  return X_WB * kinematics::ForwardKinematics(model, q) * X_FT;
}

}  // namespace

void EmulatedPulser::Configure(const PulserSettings& s) {
  RequireInRange(s.voltage_v, 100.0, 400.0, "voltage_v");
  RequireInRange(s.damping_ohm, 50.0, 500.0, "damping_ohm");
  RequireInRange(s.gain_db, -20.0, 100.0, "gain_db");
  if (!(s.prf_hz > 0.0 && s.prf_hz <= kPulserMaxPrfHz)) {
    std::ostringstream msg;
    msg << "prf_hz = " << s.prf_hz << " must lie in (0, " << kPulserMaxPrfHz
        << "] Hz";
    throw InvalidArgument("prf_hz", msg.str());
  }
  settings_ = s;
  fired_ = false;
}

bool EmulatedPulser::Fire(double t_s) {
  // A trigger inside the recovery time 1/PRF of the last pulse is ignored
  // (1 ns of slack for the board's sample-time rounding).
  if (fired_ && t_s - last_s_ < 1.0 / settings_.prf_hz - 1e-9) {
    ++refused_;
    return false;
  }
  fired_ = true;
  last_s_ = t_s;
  ++pulses_;
  return true;
}

EmulatedDigitizer::EmulatedDigitizer(const EmulatedPulser* pulser,
                                     ProbeKinematics kinematics,
                                     AcousticScene scene,
                                     DigitizerEmulation emulation)
    : pulser_(pulser),
      kin_(std::move(kinematics)),
      scene_(std::move(scene)),
      emu_(emulation) {
  if (scene_.model == nullptr)
    throw InvalidArgument("scene.model", "the acoustic scene needs a model");
  if (kin_.positioner) ValidatePositionerAxis(*kin_.positioner);
  if (!(emu_.position_noise_mm >= 0.0) ||
      !std::isfinite(emu_.position_noise_mm))
    throw InvalidArgument("position_noise_mm",
                          "position_noise_mm must be >= 0");
  if (!std::isfinite(emu_.gain_drift_db))
    throw InvalidArgument("gain_drift_db", "gain_drift_db must be finite");
  if (emu_.noise_db && !(*emu_.noise_db <= 0.0 && *emu_.noise_db >= -120.0))
    throw InvalidArgument("noise_db",
                          "noise_db (relative to full scale) must lie in "
                          "[-120, 0] dB");
  if (!(emu_.drift_duration_s > 0.0))
    throw InvalidArgument("drift_duration_s", "drift_duration_s must be > 0");
}

class EmulatedDigitizer::Lease {
 public:
  explicit Lease(EmulatedDigitizer& d) : d_(d) {
    {
      std::lock_guard lock(d_.mutex_);
      if (!d_.idle_.empty()) {
        w_ = std::move(d_.idle_.back());
        d_.idle_.pop_back();
      }
    }
    if (!w_) {
      w_ = std::make_unique<Workspace>();
      if (d_.scene_.fast_diffraction)
        w_->cache =
            std::make_unique<ultrasound::DiffractionCache>(*d_.scene_.model);
      w_->beam_defects.resize(d_.scene_.defects.size());
    }
  }
  // Returns the workspace, and its truth as the digitizer's last.
  ~Lease() {
    std::lock_guard lock(d_.mutex_);
    d_.truth_ = w_->truth;
    d_.idle_.push_back(std::move(w_));
  }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;
  Workspace& operator*() { return *w_; }

 private:
  EmulatedDigitizer& d_;
  std::unique_ptr<Workspace> w_;
};

AcousticTruth EmulatedDigitizer::last_truth() const {
  std::lock_guard lock(mutex_);
  return truth_;
}

std::size_t EmulatedDigitizer::diffraction_table_nodes() const {
  std::lock_guard lock(mutex_);
  std::size_t nodes = 0;
  for (const auto& w : idle_)
    if (w->cache) nodes += w->cache->nodes_computed();
  return nodes;
}

void EmulatedDigitizer::Configure(const DigitizerSettings& s) {
  if (!(s.sample_rate_mhz >= 1.0 &&
        s.sample_rate_mhz <= kDigitizerMaxSampleRateMhz)) {
    std::ostringstream msg;
    msg << "sample_rate_mhz = " << s.sample_rate_mhz << " must lie in [1, "
        << kDigitizerMaxSampleRateMhz << "] MHz";
    throw InvalidArgument("sample_rate_mhz", msg.str());
  }
  ultrasound::AscanSettings a;
  a.gain_db = pulser_->settings().gain_db;
  a.sample_rate_mhz = s.sample_rate_mhz;
  a.record_length_us = s.record_length_us;
  a.start_delay_us = s.delay_us;
  a.reference_fraction = scene_.reference_fraction;
  a.bits = kDigitizerBits;
  a.seed = NoiseKey(emu_.seed, kStreamAscanNoise, 0);
  const double full_scale = (1 << (kDigitizerBits - 1)) - 1;
  a.noise_rms_counts =
      emu_.noise_db ? full_scale * std::pow(10.0, *emu_.noise_db / 20.0) : 1.0;
  // The model's transmitter is whichever probe transmits.
  const ultrasound::Probe& tx = scene_.model->setup().transmitter;
  synth_ = std::make_unique<ultrasound::AscanSynthesizer>(
      a, ultrasound::PulseSpec{tx.frequency_mhz, scene_.fractional_bandwidth});
  settings_ = s;
}

int EmulatedDigitizer::record_samples() const {
  return synth_ ? synth_->samples() : 0;
}

namespace {

// The two probes (tools) in W at a trigger, from the joints and positioner
// angle the board latched, with the emulated encoders' position noise.
void ProbePosesInW(const ProbeKinematics& kin, const DigitizerEmulation& emu,
                   const TriggerEvent& t, Eigen::Isometry3d* X_WTM,
                   Eigen::Isometry3d* X_WTS) {
  if (t.X_WTM && t.X_WTS) {
    // The acquisition's own poses of the same joints: (base · FK) · tool with
    // the base turned by the positioner, the products below.
    *X_WTM = *t.X_WTM;
    *X_WTS = *t.X_WTS;
  } else if (kin.positioner) {
    const Eigen::Isometry3d turn =
        PositionerMotion(kin.positioner, t.positioner_rad);
    *X_WTM = Tool(kin.master_model, turn * kin.X_WM, kin.X_FMTM, t.q_master);
    *X_WTS = Tool(kin.slave_model, turn * kin.X_WS, kin.X_FSTS, t.q_slave);
  } else {
    *X_WTM = Tool(kin.master_model, kin.X_WM, kin.X_FMTM, t.q_master);
    *X_WTS = Tool(kin.slave_model, kin.X_WS, kin.X_FSTS, t.q_slave);
  }
  if (emu.position_noise_mm > 0.0) {
    for (int axis = 0; axis < 3; ++axis) {
      X_WTM->translation()[axis] +=
          emu.position_noise_mm *
          StandardNormal(
              NoiseKey(emu.seed, kStreamPositionNoise + axis, t.sequence));
      X_WTS->translation()[axis] +=
          emu.position_noise_mm *
          StandardNormal(
              NoiseKey(emu.seed, kStreamPositionNoise + 3 + axis, t.sequence));
    }
  }
}

// The defects near the beam, in the transmitter's beam-plane coordinates,
// into the first entries of `beam_defects` (sized for every defect of the
// scene); returns how many.
std::size_t DefectsNearBeam(const AcousticScene& scene,
                            const Eigen::Isometry3d& X_WTx,
                            std::vector<ultrasound::BeamDefect>& beam_defects) {
  std::size_t n_defects = 0;
  if (scene.defects.empty()) return 0;
  const Eigen::Isometry3d X_TxW = X_WTx.inverse();
  const auto& setup = scene.model->setup();
  const double element_mm = setup.transmitter.element_diameter_mm;
  const double reach = 4.0 * element_mm;
  const double path_mm = setup.nominal_water_path_tx_mm +
                         setup.wall.thickness_mm +
                         setup.nominal_water_path_rx_mm;
  const auto nearest_plane = [&](double z) {
    double best =
        setup.defect_planes_mm.empty() ? z : setup.defect_planes_mm[0];
    for (double plane : setup.defect_planes_mm)
      if (std::abs(plane - z) < std::abs(best - z)) best = plane;
    return best;
  };
  const auto on_a_plane = [&](double z) {
    return std::abs(nearest_plane(z) - z) <= setup.defect_plane_tolerance_mm;
  };
  const auto lateral_mm = [](const ultrasound::BeamDefect& b) {
    if (b.shape == ultrasound::BeamDefect::Shape::kDisc)
      return std::hypot(b.center_x_mm, b.center_y_mm) - 0.5 * b.diameter_mm;
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i + 1 < b.vertices_xy_mm.size(); i += 2)
      nearest = std::min(
          nearest, std::hypot(b.vertices_xy_mm[i], b.vertices_xy_mm[i + 1]));
    return nearest;
  };
  for (const SceneDefect& d : scene.defects) {
    ultrasound::BeamDefect& b = beam_defects[n_defects];
    b.shape = d.shape;
    b.transmission = d.transmission;
    if (d.shape == ultrasound::BeamDefect::Shape::kDisc) {
      const Eigen::Vector3d p = X_TxW * d.center_W;
      if (std::hypot(p.x(), p.y()) - 0.5 * d.diameter_mm > reach) continue;
      b.z_mm = p.z();
      b.center_x_mm = p.x();
      b.center_y_mm = p.y();
      b.diameter_mm = d.diameter_mm;
    } else {
      b.vertices_xy_mm.resize(2 * d.vertices_W.size());
      double z = 0.0;
      for (std::size_t i = 0; i < d.vertices_W.size(); ++i) {
        const Eigen::Vector3d p = X_TxW * d.vertices_W[i];
        b.vertices_xy_mm[2 * i] = p.x();
        b.vertices_xy_mm[2 * i + 1] = p.y();
        z += p.z();
      }
      b.z_mm = d.vertices_W.empty() ? 0.0 : z / d.vertices_W.size();
    }
    // Only what lies between the probes can shadow the beam: on a tube a
    // defect on the far side of the bore lines up with the beam axis but
    // lies behind the transmitter.
    if (b.z_mm < 0.0 || b.z_mm > path_mm) continue;
    // On a curved wall a defect beside the beam lies off the plane where
    // the beam crosses the wall (the wall curves away from the tangent
    // plane by about s²/2R at a lateral distance s). Within the beam's main
    // lobe (one element diameter) that shift stays inside the plane
    // tolerance for the radii the cell takes; a defect off every plane lies
    // farther out, where its shadow is negligible, and is left out. One
    // inside the lobe and off every plane is a setup error the model
    // reports.
    if (!on_a_plane(b.z_mm) && lateral_mm(b) > element_mm) continue;
    ++n_defects;
  }
  return n_defects;
}

// The rigid motion that takes the tangent plane of `surface` at the point
// nearest `outside_W` to the model's wall (entry face at p_W_entry, normal
// n_W into the wall from the entry side; the scanned surface a thickness
// beyond it). Identity where the surface cannot be evaluated there.
Eigen::Isometry3d ToModelWall(const parts::Surface& surface,
                              const ultrasound::WallSpec& wall,
                              const Eigen::Vector3d& outside_W) {
  parts::SurfacePoint local;
  try {
    const parts::SurfaceProjection foot = surface.Project(outside_W);
    local = surface.Evaluate(foot.u_mm, foot.v_mm);
  } catch (const InvalidArgument&) {
    return Eigen::Isometry3d::Identity();
  }
  const Eigen::Vector3d ref_p = wall.p_W_entry + wall.thickness_mm * wall.n_W;
  const Eigen::Quaterniond turn =
      Eigen::Quaterniond::FromTwoVectors(local.n_W, wall.n_W);
  return Eigen::Translation3d(ref_p) * turn * Eigen::Translation3d(-local.p_W);
}

}  // namespace

AcquisitionInfo EmulatedDigitizer::Acquire(const TriggerEvent& trigger,
                                           std::span<std::int16_t> out) {
  if (!synth_)
    throw InvalidArgument("digitizer", "configure the digitizer first");
  Eigen::Isometry3d X_WTM, X_WTS;
  ProbePosesInW(kin_, emu_, trigger, &X_WTM, &X_WTS);
  const Eigen::Isometry3d& X_WTx = scene_.master_transmits ? X_WTM : X_WTS;
  const Eigen::Isometry3d& X_WRx = scene_.master_transmits ? X_WTS : X_WTM;
  Lease lease(*this);
  Workspace& work = *lease;
  AcousticTruth& truth = work.truth;
  truth = AcousticTruth{};
  truth.X_WTx = X_WTx;
  truth.X_WRx = X_WRx;

  const std::size_t n_defects =
      DefectsNearBeam(scene_, X_WTx, work.beam_defects);
  const std::span<const ultrasound::BeamDefect> defects(
      work.beam_defects.data(), n_defects);
  ultrasound::ThroughTransmissionResult r;
  bool signal = true;
  try {
    if (scene_.wall_in_cell_frame && kin_.positioner) {
      const Eigen::Isometry3d back =
          PositionerMotion(kin_.positioner, -trigger.positioner_rad);
      const Eigen::Isometry3d X_W0Tx = back * X_WTx, X_W0Rx = back * X_WRx;
      r = work.cache ? scene_.model->Evaluate(X_W0Tx, X_W0Rx, defects,
                                              work.cache.get())
                     : scene_.model->Evaluate(X_W0Tx, X_W0Rx, defects);
    } else if (scene_.curved_wall) {
      const Eigen::Isometry3d to_wall = ToModelWall(
          *scene_.curved_wall, scene_.model->setup().wall, X_WTS.translation());
      const Eigen::Isometry3d X_LTx = to_wall * X_WTx, X_LRx = to_wall * X_WRx;
      r = work.cache
              ? scene_.model->Evaluate(X_LTx, X_LRx, defects, work.cache.get())
              : scene_.model->Evaluate(X_LTx, X_LRx, defects);
    } else {
      r = work.cache
              ? scene_.model->Evaluate(X_WTx, X_WRx, defects, work.cache.get())
              : scene_.model->Evaluate(X_WTx, X_WRx, defects);
    }
  } catch (const Infeasible&) {
    signal = false;  // the receiver sees no transmitted beam: noise only
  }
  const double drift_db =
      emu_.gain_drift_db *
      std::min(1.0, std::max(0.0, trigger.time_s) / emu_.drift_duration_s);
  const double factor =
      pulser_->amplitude_factor() * std::pow(10.0, drift_db / 20.0);
  std::array<ultrasound::Arrival, ultrasound::kMaxArrivals> arrivals;
  int count = 0;
  if (signal) {
    for (int i = 0; i < r.arrival_count; ++i) {
      arrivals[i] = r.arrivals[i];
      arrivals[i].amplitude *= factor;
    }
    count = r.arrival_count;
    truth.lateral_offset_mm = r.lateral_offset_mm;
    truth.tilt_rad = r.tilt_rad;
    truth.misalignment = r.misalignment;
    truth.peak_amplitude = count > 0 ? std::abs(arrivals[0].amplitude) : 0.0;
  }
  const ultrasound::AscanInfo a = synth_->Synthesize(
      std::span<const ultrasound::Arrival>(arrivals.data(), count),
      trigger.sequence, out);
  AcquisitionInfo info;
  info.saturated = a.saturated;
  info.saturated_samples = a.saturated_samples;
  info.min_count = a.min_count;
  info.max_count = a.max_count;
  info.signal = signal;
  return info;
}

}  // namespace utcell::hw
