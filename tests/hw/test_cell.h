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

#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/materials.h"
#include "engine/ultrasound/through_transmission.h"
#include "hw/acquisition.h"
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
