#include "hw/cell_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <span>
#include <string>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"
#include "engine/core/errors.h"
#include "hw/emulation.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

constexpr double kPi = 3.14159265358979323846;
// The master probe's radius in the tube: OD/2 − wall − water path.
constexpr double kMasterRadiusMm = 125.0 - 25.0 - testing::kTubeWaterMm;
constexpr double kSlaveRadiusMm = 125.0 + testing::kTubeWaterMm;

// Points on the outer face of a side wall of the paper box, two zig-zag
// lines of `n` points 10 mm apart around the wall's middle: "x-" (normal −x)
// or "y+" (normal +y); X along the wall, Z the outward normal.
std::vector<cell::ScanPoint> BoxWallPoints(const cell::PartDimensions& box,
                                           bool y_plus, int n) {
  std::vector<cell::ScanPoint> out;
  const Eigen::Vector3d z =
      y_plus ? Eigen::Vector3d::UnitY() : Eigen::Vector3d(-1.0, 0.0, 0.0);
  const Eigen::Vector3d x =
      y_plus ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  for (int line = 0; line < 2; ++line) {
    for (int k = 0; k < n; ++k) {
      const int j = line % 2 == 0 ? k : n - 1 - k;
      cell::ScanPoint p;
      p.u_mm = 10.0 * (j - 0.5 * (n - 1));
      p.v_mm = 0.5 * box.height_mm + 10.0 * line;
      p.X_WP.linear().col(0) = x;
      p.X_WP.linear().col(1) = z.cross(x);
      p.X_WP.linear().col(2) = z;
      p.X_WP.translation() =
          y_plus ? Eigen::Vector3d(0.5 * box.length_mm + p.u_mm, box.width_mm,
                                   p.v_mm)
                 : Eigen::Vector3d(0.0, 0.5 * box.width_mm + p.u_mm, p.v_mm);
      p.thickness_mm = box.thickness_mm;
      p.line = line;
      out.push_back(p);
    }
  }
  return out;
}

void ExpectPosesReproduced(const PlannedMotion& m,
                           const cell::DualTrajectory& plan) {
  ASSERT_EQ(m.points.size(), plan.points.size());
  for (std::size_t i = 0; i < plan.points.size(); ++i) {
    const cell::PairedPoint& pp = plan.points[i];
    const PlannedPoint& p = m.points[i];
    ASSERT_TRUE(pp.master.solved && pp.slave.solved) << i;
    const Eigen::Isometry3d X_WTM =
        MasterToolPose(m, p.q_master, p.positioner_rad);
    const Eigen::Isometry3d X_WTS =
        SlaveToolPose(m, p.q_slave, p.positioner_rad);
    const Eigen::Isometry3d X_WTM_plan =
        cell::ToolInW(plan, i, cell::Robot::kMaster);
    const Eigen::Isometry3d X_WTS_plan =
        cell::ToolInW(plan, i, cell::Robot::kSlave);
    EXPECT_LT((X_WTM.translation() - X_WTM_plan.translation()).norm(), 1e-6)
        << "master, point " << i;
    EXPECT_LT((X_WTS.translation() - X_WTS_plan.translation()).norm(), 1e-6)
        << "slave, point " << i;
    EXPECT_LT((X_WTM.linear() - X_WTM_plan.linear()).norm(), 1e-9) << i;
    EXPECT_LT((X_WTS.linear() - X_WTS_plan.linear()).norm(), 1e-9) << i;
    EXPECT_EQ(p.line, pp.point.line);
    EXPECT_EQ(p.u_mm, pp.point.u_mm);
    EXPECT_EQ(p.v_mm, pp.point.v_mm);
    EXPECT_TRUE(p.acquire);
  }
}

TEST(CellPlanTest, PositionerConventionMatchesPartPlacement) {
  // X_WM(θ) = X_CW(θ)⁻¹·X_CM must equal X_WA·Rz(−θ)·X_WA⁻¹·X_WM(0), for the
  // tube preset and for random positioner mountings.
  cell::CellModel c = cell::DualStaubliPreset(cell::PaperTubeDimensions());
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-kPi, kPi), mm(-500.0, 500.0);
  for (int trial = 0; trial < 20; ++trial) {
    if (trial > 0) {
      const Eigen::Vector3d axis =
          Eigen::Vector3d(mm(rng), mm(rng), mm(rng)).normalized();
      c.positioner.X_CA = Eigen::Translation3d(mm(rng), mm(rng), mm(rng)) *
                          Eigen::AngleAxisd(angle(rng), axis);
      c.positioner.X_AW = Eigen::Translation3d(mm(rng), mm(rng), mm(rng)) *
                          Eigen::AngleAxisd(angle(rng), axis.unitOrthogonal());
    }
    PlannedMotion m;
    m.positioner = PositionerAxisOf(c);
    const Eigen::Isometry3d X_WC0 = cell::PartPlacement(c, 0.0).inverse();
    m.X_WM = X_WC0 * c.X_CM;
    m.X_WS = X_WC0 * c.X_CS;
    for (double theta : {0.0, 0.3, -1.2, 2.9, 5.5}) {
      const Eigen::Isometry3d X_WC = cell::PartPlacement(c, theta).inverse();
      EXPECT_TRUE(MasterBase(m, theta).isApprox(X_WC * c.X_CM, 1e-12))
          << trial << " " << theta;
      EXPECT_TRUE(SlaveBase(m, theta).isApprox(X_WC * c.X_CS, 1e-12));
    }
  }
}

TEST(CellPlanTest, BoxPlanFoldsTheTurntableAngleAndReproducesThePoses) {
  const cell::PartDimensions box = cell::PaperBoxDimensions();
  ASSERT_EQ(box.length_mm, 520);
  ASSERT_EQ(box.width_mm, 500);
  ASSERT_EQ(box.height_mm, 400);
  ASSERT_EQ(box.thickness_mm, 12);
  const cell::CellModel c = cell::DualStaubliPreset(box);
  cell::PairingOptions o;
  o.master_water_path_mm = 64;
  o.slave_water_path_mm = 64;
  for (bool y_plus : {false, true}) {
    const auto points = BoxWallPoints(box, y_plus, 5);
    const cell::DualTrajectory plan = cell::PairAndSolve(c, points, o);
    const PlannedMotion m = MotionFromCellPlan(c, plan, 40.0);
    // The turntable holds one angle for the scan: folded into the bases.
    EXPECT_FALSE(m.positioner.has_value());
    if (y_plus) {
      EXPECT_GT(std::abs(plan.points[0].positioner_rad), 1.0);
    }
    for (const PlannedPoint& p : m.points) EXPECT_EQ(p.positioner_rad, 0.0);
    EXPECT_EQ(m.speed_mm_per_s, 40.0);
    EXPECT_TRUE(m.X_FMTM.isApprox(c.master_tool.X_FT));
    EXPECT_TRUE(m.X_FSTS.isApprox(c.slave_tool.X_FT));
    EXPECT_EQ(m.master_model.name, c.master.name);
    EXPECT_EQ(m.slave_model.name, c.slave.name);
    ExpectPosesReproduced(m, plan);
    // The programs build; 10 mm between points along the master path.
    const ProgramPair progs = BuildPrograms(m);
    EXPECT_TRUE(progs.master.external_rad.empty());
    EXPECT_NEAR(progs.master.s_mm[4], 40.0, 1e-6);
    EXPECT_EQ(progs.master.line_output[0], 0);
    EXPECT_EQ(progs.master.line_output[4], -1);
    EXPECT_EQ(progs.master.line_output[5], 1);
    // On a flat wall the master path is the surface path.
    EXPECT_NEAR(MasterPathPerSurfaceMm(m), 1.0, 1e-9);
  }
}

TEST(CellPlanTest, TubePlanAllRoundCarriesTheAxisAndReproducesThePoses) {
  const cell::CellModel c =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  ASSERT_TRUE(c.positioner.track_each_point);
  // 358° of one circumferential line, 15 mm apart on the outer surface.
  const auto points = testing::TubeCircumferentialLine(-390, 390, 15);
  const cell::DualTrajectory plan =
      cell::PairAndSolve(c, points, testing::TubePairing());
  const PlannedMotion m = MotionFromCellPlan(c, plan, 50.0);
  ASSERT_TRUE(m.positioner.has_value());
  EXPECT_TRUE(m.positioner->X_WA.isApprox(c.positioner.X_AW.inverse()));
  EXPECT_EQ(m.positioner->max_speed_rad_per_s,
            c.positioner.max_speed_rad_per_s);
  ExpectPosesReproduced(m, plan);
  const double dphi = 15.0 / 125.0;
  for (std::size_t i = 0; i < m.points.size(); ++i) {
    EXPECT_EQ(m.points[i].positioner_rad, plan.points[i].positioner_rad);
    // The positioner turns the point to the slave: θ + φ is constant, and
    // so the robots stand still while the part turns under them.
    EXPECT_NEAR(m.points[i].positioner_rad - m.points[0].positioner_rad,
                -dphi * static_cast<double>(i), 1e-9);
    EXPECT_LT((m.points[i].q_master - m.points[0].q_master).norm(), 1e-6);
    EXPECT_LT((m.points[i].q_slave - m.points[0].q_slave).norm(), 1e-6);
  }
  EXPECT_NEAR(std::abs(m.points.back().positioner_rad -
                       m.points.front().positioner_rad),
              780.0 / 125.0, 1e-9);
  // The path parameter is the master probe's path on the part: chords of its
  // circle of radius 125 − 25 − 64 = 36 mm.
  const ProgramPair progs = BuildPrograms(m);
  ASSERT_EQ(progs.master.external_rad.size(), m.points.size());
  EXPECT_TRUE(progs.slave.external_rad.empty());
  const double chord = 2.0 * kMasterRadiusMm * std::sin(0.5 * dphi);
  EXPECT_NEAR(progs.master.s_mm.back(),
              chord * static_cast<double>(m.points.size() - 1), 1e-6);
  EXPECT_EQ(progs.speed_limited_segments, 0);
  EmulatedStaubliController master("master", m.master_model, {}, m.positioner);
  EXPECT_NO_THROW(master.Load(progs.master));
  // Inside the bore the master probe's path is 36 / 125 of the surface's
  // (chords against arcs: × sin(δ/2) / (δ/2)).
  EXPECT_NEAR(MasterPathPerSurfaceMm(m),
              kMasterRadiusMm / 125.0 * std::sin(0.5 * dphi) / (0.5 * dphi),
              1e-9);
  EXPECT_NEAR(MasterPathPerSurfaceMm(m), 0.288, 1e-3);
  // Fed the points one at a time, from motion kinematics without them: the
  // same bits.
  PlannedMotion kinematics = m;
  kinematics.points.clear();
  MasterPathRatio fed(kinematics);
  for (const PlannedPoint& p : m.points) fed.Next(p);
  EXPECT_EQ(fed.Ratio(), MasterPathPerSurfaceMm(m));
  // No line segment: the same error.
  EXPECT_THROW(MasterPathRatio(kinematics).Ratio(), InvalidArgument);
}

TEST(CellPlanTest, TubeAxisSpeedLimitsTheScanSpeed) {
  const cell::CellModel c =
      cell::DualStaubliPreset(cell::PaperTubeDimensions());
  const auto points = testing::TubeCircumferentialLine(0, 100, 2);
  const cell::DualTrajectory plan =
      cell::PairAndSolve(c, points, testing::TubePairing());
  // 100 mm/s of the master probe on its 36 mm circle needs 2.8 rad/s of the
  // axis, above its 90°/s: the axis sets the speed, 36 mm · π/2 (chord).
  const PlannedMotion m = MotionFromCellPlan(c, plan, 100.0);
  const ProgramPair progs = BuildPrograms(m);
  const int segments = static_cast<int>(m.points.size()) - 1;
  EXPECT_EQ(progs.speed_limited_segments, segments);
  const double dphi = 2.0 / 125.0;
  const double v_axis =
      0.5 * kPi * 2.0 * kMasterRadiusMm * std::sin(0.5 * dphi) / dphi;
  for (int i = 0; i < segments; ++i)
    EXPECT_NEAR(progs.master.segment_speed_mm_per_s[i], v_axis, 1e-9) << i;
  EXPECT_NEAR(v_axis, 56.55, 0.01);
  // The controller accepts exactly that speed and refuses more.
  EmulatedStaubliController master("master", m.master_model, {}, m.positioner);
  EXPECT_NO_THROW(master.Load(progs.master));
  MotionProgram faster = progs.master;
  faster.segment_speed_mm_per_s[3] *= 1.01;
  EXPECT_THROW(master.Load(faster), Infeasible);
}

TEST(CellPlanTest, EmulatedTubeLineTriggersEveryIncrementOfArc) {
  // 62.5 mm of arc on the outer surface (28.6°) every 2.5 mm: the robots
  // stand still, the part turns; the master probe travels 62.5 · 36 / 125 =
  // 18 mm on the part, a trigger every 0.5 mm of it.
  const double increment = 0.5;
  testing::VectorSink sink;
  const EmulatedCellConfig config =
      testing::MakeTubeConfig(0, 62.5, 2.5, 50.0, increment);
  const double theta0 = config.motion.points.front().positioner_rad;
  EmulatedCell cell(config);
  FastClock clock;
  const AcquisitionResult r = cell.Run(clock, sink);
  ASSERT_TRUE(r.completed) << r.error;
  const auto& rec = sink.records;
  ASSERT_EQ(rec.size(), 37u);
  EXPECT_EQ(r.merged_increments, 0u);
  // One board sample's travel at the commanded speed.
  const double resolution = 50.0 / 10000.0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const Eigen::Vector3d pm = rec[i].X_WTM.translation();
    const Eigen::Vector3d ps = rec[i].X_WTS.translation();
    // On their circles about the tube axis, in the line's plane.
    EXPECT_NEAR(pm.head<2>().norm(), kMasterRadiusMm, 1e-6) << i;
    EXPECT_NEAR(ps.head<2>().norm(), kSlaveRadiusMm, 1e-6) << i;
    EXPECT_NEAR(pm.z(), testing::kTubeLineZMm, 1e-6) << i;
    EXPECT_NEAR(ps.z(), testing::kTubeLineZMm, 1e-6) << i;
    // Coaxial, facing each other on the normal at the angle the positioner
    // encoder read.
    const double phi = std::atan2(pm.y(), pm.x());
    EXPECT_NEAR(std::atan2(ps.y(), ps.x()), phi, 1e-9) << i;
    EXPECT_NEAR(rec[i].positioner_rad - theta0, -phi, 1e-6) << i;
    EXPECT_NEAR(rec[i].X_WTM.linear().col(2).dot(rec[i].X_WTS.linear().col(2)),
                -1.0, 1e-9);
    EXPECT_TRUE(rec[i].has_ascan());
    EXPECT_EQ(rec[i].flags & kRecordNoSignal, 0u) << i;
    if (i > 0) {
      EXPECT_NEAR((pm - rec[i - 1].X_WTM.translation()).norm(), increment,
                  resolution + 1e-6)
          << i;
      EXPECT_LT(rec[i].positioner_rad, rec[i - 1].positioner_rad);
    }
  }
  // The line's first trigger at its start, the last at its end.
  EXPECT_NEAR(rec.front().u_mm, 0.0,
              125.0 / kMasterRadiusMm * resolution + 1e-6);
  EXPECT_NEAR(rec.back().u_mm, 62.5,
              125.0 / kMasterRadiusMm * resolution + 1e-3);
  // The digitizer computed the last A-scan from the same poses.
  EXPECT_TRUE(
      cell.digitizer().last_truth().X_WTx.isApprox(rec.back().X_WTM, 1e-12));
  EXPECT_TRUE(
      cell.digitizer().last_truth().X_WRx.isApprox(rec.back().X_WTS, 1e-12));
}

TEST(CellPlanTest, TubeLineResumeReproducesLaterRecords) {
  EmulationOptions e;
  e.seed = 4;
  e.sync_offset_ms = 2.0;
  e.position_noise_mm = 0.02;
  e.missed_trigger_rate = 0.05;
  FastClock clock;
  testing::VectorSink full, resumed;
  AcquisitionOptions options;
  options.chunk_records = 5;
  ASSERT_TRUE(EmulatedCell(testing::MakeTubeConfig(0, 30, 2, 50.0, 0.5, e))
                  .Run(clock, full, options)
                  .completed);
  options.start_record = 7;
  ASSERT_TRUE(EmulatedCell(testing::MakeTubeConfig(0, 30, 2, 50.0, 0.5, e))
                  .Run(clock, resumed, options)
                  .completed);
  ASSERT_GT(full.records.size(), 10u);
  ASSERT_EQ(resumed.records.size(), full.records.size() - 7);
  for (std::size_t i = 0; i < resumed.records.size(); ++i) {
    const Record& a = full.records[i + 7];
    const Record& b = resumed.records[i];
    EXPECT_EQ(a.index, b.index);
    EXPECT_EQ(a.time_s, b.time_s);
    EXPECT_EQ(a.positioner_rad, b.positioner_rad);
    EXPECT_TRUE(a.X_WTM.matrix() == b.X_WTM.matrix());
    EXPECT_TRUE(a.X_WTS.matrix() == b.X_WTS.matrix());
    EXPECT_EQ(a.flags, b.flags);
  }
  const std::size_t n =
      static_cast<std::size_t>(full.samples.size()) / full.records.size();
  EXPECT_TRUE(std::equal(resumed.samples.begin(), resumed.samples.end(),
                         full.samples.begin() + 7 * n));
}

TEST(CellPlanTest, RejectsPlansItCannotRun) {
  const cell::PartDimensions box = cell::PaperBoxDimensions();
  const cell::CellModel c = cell::DualStaubliPreset(box);
  cell::PairingOptions o;
  o.master_water_path_mm = 64;
  o.slave_water_path_mm = 64;
  const cell::DualTrajectory plan =
      cell::PairAndSolve(c, BoxWallPoints(box, false, 4), o);
  EXPECT_THROW(MotionFromCellPlan(c, cell::DualTrajectory{}, 50.0),
               InvalidArgument);
  try {
    MotionFromCellPlan(c, plan, 0.0);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "speed_mm_per_s");
  }
  cell::DualTrajectory unsolved = plan;
  unsolved.points[2].slave.solved = false;
  try {
    MotionFromCellPlan(c, unsolved, 50.0);
    ADD_FAILURE();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "plan.points[2]");
    EXPECT_NE(std::string(e.what()).find("slave"), std::string::npos);
  }
  PlannedMotion still = MotionFromCellPlan(c, plan, 50.0);
  for (PlannedPoint& p : still.points) p.line = -1;
  EXPECT_THROW(MasterPathPerSurfaceMm(still), InvalidArgument);
  cell::DualTrajectory turning = plan;
  turning.points[1].positioner_rad += 0.1;  // the turntable holds its angle
  try {
    MotionFromCellPlan(c, turning, 50.0);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "plan.points[1].positioner_rad");
  }
  // A block at a time (the scan planner's way): the same checks, each point
  // named by its index in the whole plan, the angle compared with the plan's
  // first point's.
  const double theta0 = plan.points.front().positioner_rad;
  const std::span<const cell::PairedPoint> all(plan.points);
  for (std::size_t first = 0; first < all.size(); first += 3)
    CheckCellPlanPoints(
        c, all.subspan(first, std::min<std::size_t>(3, all.size() - first)),
        first, theta0);
  try {
    CheckCellPlanPoints(c, std::span(unsolved.points).subspan(1), 1, theta0);
    ADD_FAILURE();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "plan.points[2]");
  }
  try {
    CheckCellPlanPoints(c, all.subspan(3), 3, theta0 + 0.1);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "plan.points[3].positioner_rad");
  }
}

}  // namespace
}  // namespace utcell::hw
