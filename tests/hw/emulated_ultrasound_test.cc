#include "hw/emulated_ultrasound.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "engine/core/errors.h"
#include "engine/parts/mesh.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

TEST(EmulatedUltrasoundTest, PulserRefusesTriggersAbovePrf) {
  EmulatedPulser p;
  PulserSettings s;
  s.prf_hz = 1000.0;
  p.Configure(s);
  EXPECT_TRUE(p.Fire(0.0));
  EXPECT_FALSE(p.Fire(0.0005));
  EXPECT_TRUE(p.Fire(0.001));
  EXPECT_EQ(p.pulses(), 2u);
  EXPECT_EQ(p.refused(), 1u);
  s.prf_hz = 6000.0;
  EXPECT_THROW(p.Configure(s), InvalidArgument);
  s.prf_hz = 1000.0;
  s.voltage_v = 50.0;
  EXPECT_THROW(p.Configure(s), InvalidArgument);
}

struct Bench {
  EmulatedPulser pulser;
  PlannedMotion plan = testing::MakePlan(testing::ScanSpec{});
  std::unique_ptr<EmulatedDigitizer> digitizer;
  explicit Bench(bool fast = true, double gain_db = 10.0,
                 DigitizerEmulation emu = {},
                 std::vector<SceneDefect> defects = {},
                 std::shared_ptr<const parts::Surface> curved_wall = nullptr) {
    PulserSettings ps;
    ps.gain_db = gain_db;
    pulser.Configure(ps);
    AcousticScene scene;
    scene.model = testing::PaperModel();
    scene.fast_diffraction = fast;
    scene.defects = std::move(defects);
    scene.curved_wall = std::move(curved_wall);
    digitizer = std::make_unique<EmulatedDigitizer>(
        &pulser,
        ProbeKinematics{plan.master_model, plan.slave_model, plan.X_WM,
                        plan.X_WS, plan.X_FMTM, plan.X_FSTS},
        scene, emu);
    DigitizerSettings ds;
    ds.delay_us = scene.model->NominalTimeOfFlightUs() - 1.0;
    digitizer->Configure(ds);
  }
  // Master at plan point i, slave at plan point j (same line).
  AcquisitionInfo At(int i, int j, std::vector<std::int16_t>* out) {
    TriggerEvent e;
    e.sequence = 17;
    e.q_master = plan.points[i].q_master;
    e.q_slave = plan.points[j].q_slave;
    out->assign(digitizer->record_samples(), 0);
    return digitizer->Acquire(e, *out);
  }
};

int Peak(const std::vector<std::int16_t>& v) {
  int m = 0;
  for (auto x : v) m = std::max(m, std::abs(static_cast<int>(x)));
  return m;
}

TEST(EmulatedUltrasoundTest, MisalignedProbesLoseAmplitude) {
  Bench b;
  EXPECT_EQ(b.digitizer->record_samples(), 1000);  // 50 MHz × 20 µs
  std::vector<std::int16_t> coaxial, off1, off3;
  b.At(4, 4, &coaxial);
  EXPECT_NEAR(b.digitizer->last_truth().lateral_offset_mm, 0.0, 1e-3);
  EXPECT_NEAR(b.digitizer->last_truth().misalignment, 1.0, 1e-3);
  b.At(4, 6, &off1);  // slave 1 mm further along the line
  EXPECT_NEAR(b.digitizer->last_truth().lateral_offset_mm, 1.0, 1e-3);
  const double m1 = b.digitizer->last_truth().misalignment;
  b.At(4, 10, &off3);
  EXPECT_NEAR(b.digitizer->last_truth().lateral_offset_mm, 3.0, 1e-3);
  const double m3 = b.digitizer->last_truth().misalignment;
  EXPECT_LT(m1, 1.0);
  EXPECT_LT(m3, m1);
  EXPECT_GT(Peak(coaxial), Peak(off1));
  EXPECT_GT(Peak(off1), Peak(off3));
  EXPECT_NEAR(Peak(off3) / static_cast<double>(Peak(coaxial)), m3, 0.02);
}

// The scanned side of the fixture's wall (z = 12, outward +z) as a mesh
// sheet 600 mm square about the patch centre, turned by `tilt_rad` about
// the line through the centre along W x.
std::shared_ptr<const parts::Surface> Sheet(double tilt_rad) {
  const Eigen::Vector3d centre(10, 1, testing::kWallMm);  // the patch centre
  const Eigen::AngleAxisd turn(tilt_rad, Eigen::Vector3d::UnitX());
  parts::TriangleMesh m;
  for (auto [x, y] : {std::pair{-300.0, -300.0},
                      {300.0, -300.0},
                      {300.0, 300.0},
                      {-300.0, 300.0}})
    m.vertices.push_back(centre + turn * Eigen::Vector3d(x, y, 0));
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return std::make_shared<parts::MeshSurface>(std::move(m), testing::kWallMm);
}

// A curved wall: the model sees the surface's tangent plane at the slave
// probe's foot. The fixture's own plane gives the flat model's A-scan; the
// same probes over a sheet tilted by 10° see a tilted wall and lose.
TEST(EmulatedUltrasoundTest, CurvedWallIsTheLocalTangentPlane) {
  Bench flat, same(true, 10.0, {}, {}, Sheet(0.0)),
      tilted(true, 10.0, {}, {}, Sheet(10.0 * M_PI / 180));
  for (int i : {0, 4, 20}) {
    std::vector<std::int16_t> a, b, c;
    flat.At(i, i, &a);
    same.At(i, i, &b);
    int worst = 0;
    for (std::size_t k = 0; k < a.size(); ++k)
      worst = std::max(worst, std::abs(a[k] - b[k]));
    EXPECT_LE(worst, 1) << "point " << i;
    tilted.At(i, i, &c);
    // Refracted at 10° incidence, the beam leaves the 12 mm PMMA wall
    // 12·sin(θi − θr)/cos θr ≈ 1.9 mm aside (θr = 18.9°, Snell).
    EXPECT_NEAR(tilted.digitizer->last_truth().lateral_offset_mm, 1.9, 0.2);
    EXPECT_LT(tilted.digitizer->last_truth().misalignment, 0.97);
    EXPECT_LT(Peak(c), 0.97 * Peak(a)) << "point " << i;
  }
}

TEST(EmulatedUltrasoundTest, FastDiffractionMatchesTheQuadrature) {
  Bench fast(true), exact(false);
  for (int j : {4, 5, 7, 12}) {
    std::vector<std::int16_t> a, b;
    fast.At(4, j, &a);
    exact.At(4, j, &b);
    int worst = 0;
    for (std::size_t k = 0; k < a.size(); ++k)
      worst = std::max(worst, std::abs(a[k] - b[k]));
    EXPECT_LE(worst, 2) << "slave at point " << j;
  }
  EXPECT_GT(fast.digitizer->diffraction_table_nodes(), 0u);
  EXPECT_EQ(exact.digitizer->diffraction_table_nodes(), 0u);
}

TEST(EmulatedUltrasoundTest, SaturatesAtHighGain) {
  Bench b(true, 45.0);
  std::vector<std::int16_t> out;
  const AcquisitionInfo info = b.At(4, 4, &out);
  EXPECT_TRUE(info.saturated);
  EXPECT_GT(info.saturated_samples, 0);
  EXPECT_EQ(info.max_count, 2047);
}

TEST(EmulatedUltrasoundTest, PositionNoiseMovesTheTrueProbePoses) {
  DigitizerEmulation emu;
  emu.position_noise_mm = 0.2;
  emu.seed = 9;
  Bench b(true, 10.0, emu);
  std::vector<std::int16_t> out;
  double sum2 = 0.0;
  const int n = 200;
  for (int k = 0; k < n; ++k) {
    TriggerEvent e;
    e.sequence = static_cast<std::uint64_t>(k);
    e.q_master = b.plan.points[4].q_master;
    e.q_slave = b.plan.points[4].q_slave;
    out.assign(1000, 0);
    b.digitizer->Acquire(e, out);
    const Eigen::Vector3d d =
        b.digitizer->last_truth().X_WTx.translation() -
        MasterToolPose(b.plan, e.q_master, 0.0).translation();
    sum2 += d.squaredNorm();
  }
  // Three axes of σ = 0.2 mm.
  EXPECT_NEAR(std::sqrt(sum2 / n), std::sqrt(3.0) * 0.2, 0.05);
}

TEST(EmulatedUltrasoundTest, DefectInTheBeamShadowsTheSignal) {
  const Eigen::Vector3d centre =
      MasterToolPose(testing::MakePlan(testing::ScanSpec{}),
                     testing::MakePlan(testing::ScanSpec{}).points[4].q_master,
                     0.0)
          .translation();
  SceneDefect disc;
  disc.center_W = Eigen::Vector3d(centre.x(), centre.y(), 6.0);  // mid-wall
  disc.diameter_mm = 6.0;
  Bench clear, shadowed(true, 10.0, {}, {disc});
  std::vector<std::int16_t> a, b;
  clear.At(4, 4, &a);
  shadowed.At(4, 4, &b);
  // The W defect reaches the model as the centred 6 mm disc 67 mm from the
  // transmitter: the A-scan drops by the model's shadow factor.
  ultrasound::BeamDefect beam;
  beam.z_mm = testing::kWaterMm + 6.0;
  beam.diameter_mm = 6.0;
  const ultrasound::BeamDefect list[] = {beam};
  const auto r = testing::PaperModel()->Evaluate(
      testing::TransmitterPose(0, 0), testing::ReceiverPose(0, 0), list);
  const double expected_db = 20.0 * std::log10(std::abs(r.shadow));
  EXPECT_LT(expected_db, -4.0);
  const double db = 20.0 * std::log10(static_cast<double>(Peak(b)) / Peak(a));
  EXPECT_NEAR(db, expected_db, 0.2);
}

// The paper's probes on a turning plan (a 40 mm arm about the positioner's
// axis), the pulser at 10 dB, the digitizer's window 1 µs before the nominal
// time of flight.
struct TurningRig {
  TurningRig() {
    PulserSettings ps;
    ps.gain_db = 10.0;
    pulser.Configure(ps);
    DigitizerSettings ds;
    ds.delay_us = scene.model->NominalTimeOfFlightUs() - 1.0;
    digitizer.Configure(ds);
  }
  const PlannedMotion plan = testing::MakeTurningPlan(40.0, 0.01, 2);
  EmulatedPulser pulser;
  AcousticScene scene{.model = testing::PaperModel()};
  EmulatedDigitizer digitizer{
      &pulser,
      ProbeKinematics{plan.master_model, plan.slave_model, plan.X_WM, plan.X_WS,
                      plan.X_FMTM, plan.X_FSTS, plan.positioner},
      scene};
};

TEST(EmulatedUltrasoundTest, ProbePosesFollowThePositionerAngle) {
  TurningRig rig;
  const PlannedMotion& plan = rig.plan;
  EmulatedDigitizer& digitizer = rig.digitizer;
  std::vector<std::int16_t> out(digitizer.record_samples());
  int first_peak = 0;
  for (double theta : {0.0, 0.3, -1.1}) {
    TriggerEvent e;
    e.q_master = plan.points[0].q_master;
    e.q_slave = plan.points[0].q_slave;
    e.positioner_rad = theta;
    digitizer.Acquire(e, out);
    const AcousticTruth& t = digitizer.last_truth();
    EXPECT_TRUE(
        t.X_WTx.isApprox(MasterToolPose(plan, e.q_master, theta), 1e-12));
    EXPECT_TRUE(t.X_WRx.isApprox(SlaveToolPose(plan, e.q_slave, theta), 1e-12));
    // Both probes turn with the cell about an axis parallel to the beam:
    // still coaxial, the same A-scan (same sequence, same noise).
    EXPECT_NEAR(t.misalignment, 1.0, 1e-6);
    if (theta == 0.0) first_peak = Peak(out);
    EXPECT_NEAR(Peak(out), first_peak, 1);
  }
  const Eigen::Vector3d moved =
      digitizer.last_truth().X_WTx.translation() -
      MasterToolPose(plan, plan.points[0].q_master, 0.0).translation();
  EXPECT_NEAR(moved.norm(), 2.0 * 40.0 * std::sin(0.55), 1e-9);
}

// The tool poses the acquisition computes for a record (MasterToolPose,
// SlaveToolPose of the motion the digitizer was set up with), handed in with
// the trigger, are the poses the digitizer computes itself, bit for bit, with
// the positioner turned or not: the same A-scan and the same truth. Poses
// that differ are taken as given (so the digitizer does not compute them).
TEST(EmulatedUltrasoundTest, GivenToolPosesAreTheComputedOnesBitForBit) {
  for (const double theta : {0.0, 0.3, -1.1}) {
    TurningRig rig;
    const PlannedMotion& plan = rig.plan;
    EmulatedDigitizer& digitizer = rig.digitizer;
    std::vector<std::int16_t> computed(digitizer.record_samples());
    std::vector<std::int16_t> given(computed.size());
    TriggerEvent e;
    e.sequence = 7;
    e.q_master = plan.points[1].q_master;
    e.q_slave = plan.points[1].q_slave;
    e.positioner_rad = theta;
    digitizer.Acquire(e, computed);
    const AcousticTruth truth = digitizer.last_truth();
    const Eigen::Isometry3d X_WTM = MasterToolPose(plan, e.q_master, theta);
    const Eigen::Isometry3d X_WTS = SlaveToolPose(plan, e.q_slave, theta);
    EXPECT_EQ(truth.X_WTx.matrix(), X_WTM.matrix()) << theta;
    EXPECT_EQ(truth.X_WRx.matrix(), X_WTS.matrix()) << theta;
    e.X_WTM = &X_WTM;
    e.X_WTS = &X_WTS;
    digitizer.Acquire(e, given);
    EXPECT_EQ(given, computed) << theta;
    EXPECT_EQ(digitizer.last_truth().X_WTx.matrix(), X_WTM.matrix());
    Eigen::Isometry3d moved = X_WTM;
    moved.translation().x() += 1.0;
    e.X_WTM = &moved;
    digitizer.Acquire(e, given);
    EXPECT_EQ(digitizer.last_truth().X_WTx.matrix(), moved.matrix());
  }
}

}  // namespace
}  // namespace utcell::hw
