#pragma once

// Test and benchmark fixture: the paper's box-wall scan on a flat 12 mm PMMA
// wall (entry face z = 0 of W, normal +z), master probe transmitting from
// 61 mm in front (+z beam), slave probe 61 mm behind looking back (−z), both
// probes on real RX160 / TX90XL kinematics with joints from IK. The robot
// bases are placed so that a comfortable joint vector reaches the patch
// centre.

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"
#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/materials.h"
#include "engine/ultrasound/through_transmission.h"
#include "hw/acquisition.h"
#include "hw/cell_plan.h"
#include "hw/emulation.h"

namespace utcell::hw::testing {

inline constexpr double kWallMm = 12.0;
inline constexpr double kWaterMm = 61.0;

inline Eigen::Isometry3d TransmitterPose(double u, double v) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() = Eigen::Vector3d(u, v, -kWaterMm);
  return X;
}

inline Eigen::Isometry3d ReceiverPose(double u, double v) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()).matrix();
  X.translation() = Eigen::Vector3d(u, v, kWallMm + kWaterMm);
  return X;
}

struct ScanSpec {
  double u0_mm = 0.0, v0_mm = 0.0;
  double length_u_mm = 20.0;  ///< along a line
  double length_v_mm = 2.0;   ///< across lines
  double pitch_mm = 0.5;      ///< point spacing and line spacing
  double speed_mm_per_s = 50.0;
};

inline Joints Solve(const kinematics::OpwModel& model,
                    const Eigen::Isometry3d& X_BF, const Joints& q_prev) {
  kinematics::IkSolutions ws;
  kinematics::Selection sel;
  kinematics::SelectOptions opt;
  opt.config = kinematics::ConfigurationOf(model, q_prev);
  if (!kinematics::InverseKinematicsNearest(model, X_BF, q_prev, opt, &ws,
                                            &sel))
    throw std::runtime_error("test plan: IK failed");
  return sel.q;
}

/// A zigzag raster along u, lines stepping in v, as the cell's planner would
/// give it (joints from IK with configuration continuity).
inline PlannedMotion MakePlan(const ScanSpec& s) {
  PlannedMotion m;
  m.master_model = kinematics::Rx160();
  m.slave_model = kinematics::Tx90Xl();
  m.X_FMTM.translation() = Eigen::Vector3d(0, 0, 150);
  m.X_FSTS.translation() = Eigen::Vector3d(0, 0, 80);
  m.speed_mm_per_s = s.speed_mm_per_s;
  Joints qm0, qs0;
  qm0 << 0.0, 0.3, 1.2, 0.0, 0.9, 0.0;
  qs0 << 0.2, 0.2, 1.3, 0.1, 0.8, 0.3;
  const double uc = s.u0_mm + 0.5 * s.length_u_mm;
  const double vc = s.v0_mm + 0.5 * s.length_v_mm;
  m.X_WM =
      TransmitterPose(uc, vc) *
      (kinematics::ForwardKinematics(m.master_model, qm0) * m.X_FMTM).inverse();
  m.X_WS =
      ReceiverPose(uc, vc) *
      (kinematics::ForwardKinematics(m.slave_model, qs0) * m.X_FSTS).inverse();
  const int nu = static_cast<int>(std::lround(s.length_u_mm / s.pitch_mm));
  const int nv = static_cast<int>(std::lround(s.length_v_mm / s.pitch_mm));
  Joints qm = qm0, qs = qs0;
  for (int line = 0; line <= nv; ++line) {
    for (int k = 0; k <= nu; ++k) {
      const int i = line % 2 == 0 ? k : nu - k;
      PlannedPoint p;
      p.u_mm = s.u0_mm + i * s.pitch_mm;
      p.v_mm = s.v0_mm + line * s.pitch_mm;
      p.line = line;
      p.acquire = true;
      qm = Solve(m.master_model,
                 m.X_WM.inverse() * TransmitterPose(p.u_mm, p.v_mm) *
                     m.X_FMTM.inverse(),
                 qm);
      qs = Solve(
          m.slave_model,
          m.X_WS.inverse() * ReceiverPose(p.u_mm, p.v_mm) * m.X_FSTS.inverse(),
          qs);
      p.q_master = qm;
      p.q_slave = qs;
      m.points.push_back(p);
    }
  }
  return m;
}

/// MakePlan's robots standing still at the patch centre while a positioner
/// turns the part: the axis parallel to W z, `radius_mm` from both probes
/// (along −x_W), the angle 0, step_rad, … over `points` points of line 0.
/// The probes then circle the axis in W, coaxial.
inline PlannedMotion MakeTurningPlan(double radius_mm, double step_rad,
                                     int points, double speed_mm_per_s = 50) {
  ScanSpec spec;
  spec.length_u_mm = 0.0;
  spec.length_v_mm = 0.0;
  spec.speed_mm_per_s = speed_mm_per_s;
  PlannedMotion m = MakePlan(spec);  // one point at the patch centre
  const PlannedPoint still = m.points.front();
  PositionerAxis axis;
  axis.X_WA.translation() =
      TransmitterPose(spec.u0_mm, spec.v0_mm).translation() -
      Eigen::Vector3d(radius_mm, 0.0, 0.0);
  m.positioner = axis;
  m.points.clear();
  for (int i = 0; i < points; ++i) {
    PlannedPoint p = still;
    p.positioner_rad = step_rad * i;
    p.u_mm = radius_mm * step_rad * i;
    m.points.push_back(p);
  }
  return m;
}

inline ultrasound::ThroughTransmissionSetup PaperSetup() {
  ultrasound::ThroughTransmissionSetup s;
  s.transmitter = {2.25, 12.7};
  s.receiver = {2.25, 12.7};
  s.water = *ultrasound::FindMaterial("water");
  s.wall.material = *ultrasound::FindMaterial("pmma");
  s.wall.thickness_mm = kWallMm;
  s.nominal_water_path_tx_mm = kWaterMm;
  s.nominal_water_path_rx_mm = kWaterMm;
  s.defect_planes_mm = {kWaterMm + 0.5 * kWallMm};
  return s;
}

inline std::shared_ptr<const ultrasound::ThroughTransmissionModel>
PaperModel() {
  static std::once_flag once;
  static std::shared_ptr<const ultrasound::ThroughTransmissionModel> model;
  std::call_once(once, [] {
    model =
        std::make_shared<ultrasound::ThroughTransmissionModel>(PaperSetup());
  });
  return model;
}

inline EmulatedCellConfig MakeConfig(const ScanSpec& s,
                                     EmulationOptions emulation = {}) {
  EmulatedCellConfig c;
  c.motion = MakePlan(s);
  c.board.increment_mm = s.pitch_mm;
  c.board.sample_rate_hz = 10000.0;
  c.pulser.gain_db = 10.0;
  c.digitizer.sample_rate_mhz = 50.0;
  c.digitizer.record_length_us = 20.0;
  c.scene.model = PaperModel();
  c.digitizer.delay_us = ultrasound::StartDelayForTimeOfFlightUs(
      c.scene.model->NominalTimeOfFlightUs(), 1.0);
  c.emulation = emulation;
  return c;
}

// --- seed 000's tube on the dual_staubli cell (positioner tracking) -------

inline constexpr double kTubeWaterMm = 64.0;  // the cell tests' water paths
/// The line's axial position: the section the preset centres in front of
/// the slave (engine/cell/cell.cc).
inline constexpr double kTubeLineZMm = 1500.0 - 175.0;

/// Point frames of one circumferential line on the tube's outer surface at
/// z_W = kTubeLineZMm: arc length a (mm, counter-clockwise from +x_W) from
/// arc0_mm every pitch_mm to arc1_mm; Z = outward normal, X = the
/// circumferential direction, u = arc length, v = z.
inline std::vector<cell::ScanPoint> TubeCircumferentialLine(double arc0_mm,
                                                            double arc1_mm,
                                                            double pitch_mm,
                                                            int line = 0) {
  const cell::PartDimensions tube = cell::PaperTubeDimensions();
  const double ro = 0.5 * tube.outer_diameter_mm;
  const int n = static_cast<int>(std::lround((arc1_mm - arc0_mm) / pitch_mm));
  std::vector<cell::ScanPoint> out(n + 1);
  for (int i = 0; i <= n; ++i) {
    const double a = arc0_mm + i * pitch_mm, phi = a / ro;
    const Eigen::Vector3d z(std::cos(phi), std::sin(phi), 0.0);
    const Eigen::Vector3d x(-std::sin(phi), std::cos(phi), 0.0);
    cell::ScanPoint& p = out[i];
    p.X_WP.linear().col(0) = x;
    p.X_WP.linear().col(1) = z.cross(x);
    p.X_WP.linear().col(2) = z;
    p.X_WP.translation() = ro * z + kTubeLineZMm * Eigen::Vector3d::UnitZ();
    p.thickness_mm = tube.thickness_mm;
    p.line = line;
    p.u_mm = a;
    p.v_mm = kTubeLineZMm;
  }
  return out;
}

inline cell::PairingOptions TubePairing() {
  cell::PairingOptions o;
  o.master_water_path_mm = kTubeWaterMm;
  o.slave_water_path_mm = kTubeWaterMm;
  return o;
}

/// The flat-wall model of the tube wall at the beam: 25 mm GFRP, 64 mm water
/// both sides, the wall the tangent plane of the patch the preset's rotary
/// axis presents to the slave (outward normal patch_normal_C), given in W at
/// positioner angle 0 (AcousticScene::wall_in_cell_frame); the master
/// transmits from inside, so the entry face is the bore, r = 100 mm.
inline std::shared_ptr<const ultrasound::ThroughTransmissionModel> TubeModel() {
  static std::once_flag once;
  static std::shared_ptr<const ultrasound::ThroughTransmissionModel> model;
  std::call_once(once, [] {
    const cell::PartDimensions tube = cell::PaperTubeDimensions();
    const cell::CellModel c = cell::DualStaubliPreset(tube);
    const Eigen::Vector3d n_W0 =
        cell::PartPlacement(c, 0.0).linear().transpose() * c.patch_normal_C;
    ultrasound::ThroughTransmissionSetup s;
    s.wall.n_W = n_W0;
    s.wall.p_W_entry =
        kTubeLineZMm * Eigen::Vector3d::UnitZ() +
        (0.5 * tube.outer_diameter_mm - tube.thickness_mm) * n_W0;
    s.transmitter = {2.25, 12.7};
    s.receiver = {2.25, 12.7};
    s.water = *ultrasound::FindMaterial("water");
    s.wall.material = *ultrasound::FindMaterial("gfrp");
    s.wall.thickness_mm = cell::PaperTubeDimensions().thickness_mm;
    s.nominal_water_path_tx_mm = kTubeWaterMm;
    s.nominal_water_path_rx_mm = kTubeWaterMm;
    model = std::make_shared<ultrasound::ThroughTransmissionModel>(s);
  });
  return model;
}

/// An emulated run of a circumferential tube line planned on the preset (the
/// master transmits from inside).
inline EmulatedCellConfig MakeTubeConfig(double arc0_mm, double arc1_mm,
                                         double pitch_mm, double speed_mm_per_s,
                                         double increment_mm,
                                         EmulationOptions emulation = {}) {
  const cell::CellModel cell =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  const auto points = TubeCircumferentialLine(arc0_mm, arc1_mm, pitch_mm);
  const cell::DualTrajectory plan =
      cell::PairAndSolve(cell, points, TubePairing());
  EmulatedCellConfig c;
  c.motion = MotionFromCellPlan(cell, plan, speed_mm_per_s);
  c.board.increment_mm = increment_mm;
  c.board.sample_rate_hz = 10000.0;
  c.pulser.gain_db = 20.0;
  c.digitizer.sample_rate_mhz = 50.0;
  c.digitizer.record_length_us = 20.0;
  c.scene.model = TubeModel();
  c.scene.wall_in_cell_frame = true;
  c.digitizer.delay_us = ultrasound::StartDelayForTimeOfFlightUs(
      c.scene.model->NominalTimeOfFlightUs(), 1.0);
  c.emulation = emulation;
  return c;
}

/// Keeps everything it is given.
class VectorSink : public RecordSink {
 public:
  void Consume(std::span<const Record> records,
               std::span<const std::int16_t> samples) override {
    chunks.push_back(records.size());
    this->records.insert(this->records.end(), records.begin(), records.end());
    this->samples.insert(this->samples.end(), samples.begin(), samples.end());
  }
  std::vector<std::size_t> chunks;
  std::vector<Record> records;
  std::vector<std::int16_t> samples;
};

}  // namespace utcell::hw::testing
