#include "engine/cell/pairing.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <span>
#include <stdexcept>
#include <thread>
#include <vector>

#include "engine/cell/checks.h"
#include "engine/core/errors.h"
#include "tests/engine/cell/scan_fixtures.h"

namespace utcell::cell {
namespace {

constexpr double kPi = 3.14159265358979323846;
using testing::BoxWallMiddle;
using testing::Frames;
using testing::TubeRaster;

Eigen::Isometry3d RandomPose(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Quaterniond q(u(*rng), u(*rng), u(*rng), u(*rng));
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = 500 * Eigen::Vector3d(u(*rng), u(*rng), u(*rng));
  return X;
}

TEST(ProbePoses, CoaxialFacingAtTheWaterPathsAndTiedToX) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> len(1, 100), roll(-kPi, kPi);
  for (int k = 0; k < 200; ++k) {
    const Eigen::Isometry3d X_WP = RandomPose(&rng);
    const double t = len(rng), z1 = len(rng), z2 = len(rng), r = roll(rng);
    Eigen::Isometry3d X_WTM, X_WTS;
    ProbePoses(X_WP, t, z1, z2, r, 0.0, &X_WTM, &X_WTS);
    const Eigen::Vector3d z = X_WP.linear().col(2);
    const Eigen::Vector3d p = X_WP.translation();
    // Slave outside at z2 looking back at the part, master inside at t + z1.
    EXPECT_TRUE(X_WTS.translation().isApprox(p + z2 * z, 1e-12));
    EXPECT_TRUE(X_WTM.translation().isApprox(p - (t + z1) * z, 1e-12));
    EXPECT_TRUE(X_WTS.linear().col(2).isApprox(-z, 1e-12));
    EXPECT_TRUE(X_WTM.linear().col(2).isApprox(z, 1e-12));
    EXPECT_NEAR((X_WTS.translation() - X_WTM.translation()).norm(), z1 + t + z2,
                1e-9);
    // Tool X axes: the slave's is P's X, the master's P's X turned by r.
    EXPECT_TRUE(X_WTS.linear().col(0).isApprox(X_WP.linear().col(0), 1e-12));
    const Eigen::Vector3d x_m =
        std::cos(r) * X_WP.linear().col(0) + std::sin(r) * X_WP.linear().col(1);
    EXPECT_TRUE(X_WTM.linear().col(0).isApprox(x_m, 1e-12));
  }
}

PairingOptions Paper() {
  PairingOptions o;
  o.master_water_path_mm = 64;
  o.slave_water_path_mm = 60;
  return o;
}

// ProbePoses (the rolls' rotations kept per thread) is, bit for bit, the
// products with Eigen's AngleAxis: random frames, water paths and rolls,
// the same two rolls again and again (the cache's hits, on this thread and
// on another) and a new roll at every pose (its misses).
TEST(ProbePoses, TheSameBitsAsTheAngleAxisProducts) {
  std::mt19937_64 rng(2024);
  std::uniform_real_distribution<double> u(-1.0, 1.0), len(0.0, 900.0);
  const auto check = [&](int poses, bool new_rolls) {
    const double rolls[2] = {u(rng) * 3.2, u(rng) * 3.2};
    for (int n = 0; n < poses; ++n) {
      Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
      X_WP.linear() = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng))
                          .normalized()
                          .toRotationMatrix();
      X_WP.translation() = Eigen::Vector3d(len(rng), len(rng), len(rng));
      const double thickness = len(rng) / 20, zm = len(rng) / 9,
                   zs = len(rng) / 9;
      const double rm = new_rolls ? u(rng) * 7 : rolls[0];
      const double rs = new_rolls ? u(rng) * 7 : rolls[n % 3 == 0 ? 0 : 1];
      Eigen::Isometry3d X_WTM, X_WTS;
      ProbePoses(X_WP, thickness, zm, zs, rm, rs, &X_WTM, &X_WTS);
      const Eigen::Isometry3d want_s =
          X_WP * Eigen::Translation3d(0, 0, zs) *
          Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()) *
          Eigen::AngleAxisd(rs, Eigen::Vector3d::UnitZ());
      const Eigen::Isometry3d want_m =
          X_WP * Eigen::Translation3d(0, 0, -(thickness + zm)) *
          Eigen::AngleAxisd(rm, Eigen::Vector3d::UnitZ());
      ASSERT_TRUE(X_WTS.matrix() == want_s.matrix()) << n;
      ASSERT_TRUE(X_WTM.matrix() == want_m.matrix()) << n;
      ASSERT_EQ(std::memcmp(X_WTS.data(), want_s.data(), 16 * sizeof(double)),
                0);
      ASSERT_EQ(std::memcmp(X_WTM.data(), want_m.data(), 16 * sizeof(double)),
                0);
    }
  };
  check(5000, false);
  check(5000, true);
  std::thread other([&] { check(2000, false); });
  other.join();
  check(2000, false);
}

TEST(PairAndSolve, ForwardKinematicsReproducesTheFlangePoses) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const auto points = Frames(BoxWallMiddle(box, "y-", 10, 2), 12, true);
  const DualTrajectory tr = PairAndSolve(cell, points, Paper());
  ASSERT_EQ(tr.points.size(), points.size());
  double worst = 0;
  for (const PairedPoint& pp : tr.points) {
    ASSERT_TRUE(pp.master.solved && pp.slave.solved);
    EXPECT_FALSE(pp.master.config_changed || pp.slave.config_changed);
    EXPECT_EQ(pp.master.config, tr.master_config);
    const std::size_t i = &pp - tr.points.data();
    for (int r = 0; r < 2; ++r) {
      const RobotPoint& rp = r == 0 ? pp.master : pp.slave;
      const kinematics::OpwModel& m = r == 0 ? cell.master : cell.slave;
      const RobotPoses poses =
          PosesAt(cell, tr, i, r == 0 ? Robot::kMaster : Robot::kSlave);
      const Eigen::Matrix4d d =
          kinematics::ForwardKinematics(m, rp.q).matrix() - poses.X_BF.matrix();
      worst = std::max(worst, d.cwiseAbs().maxCoeff());
    }
    // The chain closes in the cell: base · tool = placement · tool-in-W.
    const Eigen::Isometry3d X_CW = PartPlacement(cell, pp.positioner_rad);
    const RobotPoses master = PosesAt(cell, tr, i, Robot::kMaster);
    EXPECT_TRUE((cell.X_CM * master.X_BT).isApprox(X_CW * master.X_WT, 1e-12));
    EXPECT_TRUE(
        (master.X_BF * cell.master_tool.X_FT).isApprox(master.X_BT, 1e-12));
    EXPECT_TRUE(ToolInW(tr, i, Robot::kMaster).matrix() ==
                master.X_WT.matrix());
    // The probes from the solved joints: coaxial and facing, z1 + t + z2.
    const Eigen::Isometry3d X_CTM =
        cell.X_CM * kinematics::ForwardKinematics(cell.master, pp.master.q) *
        cell.master_tool.X_FT;
    const Eigen::Isometry3d X_CTS =
        cell.X_CS * kinematics::ForwardKinematics(cell.slave, pp.slave.q) *
        cell.slave_tool.X_FT;
    const Eigen::Vector3d axis = X_CTM.linear().col(2);
    EXPECT_NEAR(axis.dot(X_CTS.linear().col(2)), -1.0, 1e-12);
    const Eigen::Vector3d gap = X_CTS.translation() - X_CTM.translation();
    EXPECT_NEAR(gap.dot(axis), 64 + 12 + 60, 1e-9);
    EXPECT_NEAR((gap - gap.dot(axis) * axis).norm(), 0, 1e-9);
  }
  EXPECT_LT(worst, 1e-9);
}

// The poses are computed from the point, not stored: the same bits as the
// probe poses of the pairing, with the water paths and rolls it recorded.
TEST(PairAndSolve, PosesFollowFromThePointFrameBitForBit) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube);
  PairingOptions o = Paper();
  o.master_water_path_mm = 58.5;
  o.slave_water_path_mm = 66.25;
  o.slave_roll_rad = 0.125;
  const auto points =
      Frames(TubeRaster(tube, 1200, 1300, 0, kPi * 250 - 15, 30, 5), 25, true);
  const DualTrajectory tr = PairAndSolve(cell, points, o);
  EXPECT_EQ(tr.master_water_path_mm, 58.5);
  EXPECT_EQ(tr.slave_water_path_mm, 66.25);
  EXPECT_EQ(tr.slave_roll_rad, 0.125);
  ASSERT_EQ(tr.points.size(), points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    Eigen::Isometry3d X_WTM, X_WTS;
    ProbePoses(points[i].X_WP, points[i].thickness_mm, 58.5, 66.25,
               tr.master_roll_rad, 0.125, &X_WTM, &X_WTS);
    EXPECT_TRUE(ToolInW(tr, i, Robot::kMaster).matrix() == X_WTM.matrix());
    EXPECT_TRUE(ToolInW(tr, i, Robot::kSlave).matrix() == X_WTS.matrix());
    const RobotPoses s = PosesAt(cell, tr, i, Robot::kSlave);
    EXPECT_TRUE(s.X_WT.matrix() == X_WTS.matrix());
    const Eigen::Isometry3d X_CW =
        PartPlacement(cell, tr.points[i].positioner_rad);
    EXPECT_TRUE((cell.X_CS * s.X_BT).isApprox(X_CW * X_WTS, 1e-12));
    ASSERT_TRUE(tr.points[i].slave.solved);
    EXPECT_LT((kinematics::ForwardKinematics(cell.slave, tr.points[i].slave.q)
                   .matrix() -
               s.X_BF.matrix())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9);
  }
  // What a point costs in memory (planning holds one per raster point): the
  // joints and flags of both arms and the point, no pose per arm.
  EXPECT_LE(sizeof(RobotPoint), 64u);
  EXPECT_LE(sizeof(PairedPoint), sizeof(ScanPoint) + 16 + 2 * 64);
}

TEST(PairAndSolve, BarPointsOutOfTheOpenTopOfTheBox) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const DualTrajectory tr = PairAndSolve(
      cell, Frames(BoxWallMiddle(box, "x+", 10, 5), 12, true), Paper());
  for (std::size_t i = 0; i < tr.points.size(); ++i) {
    const Eigen::Vector3d bar_W = ToolInW(tr, i, Robot::kMaster).linear() *
                                  cell.master_tool.bar_direction_T;
    EXPECT_NEAR(bar_W.dot(Eigen::Vector3d::UnitZ()), 1.0, 1e-12);
  }
}

// Seed 000 §4.2: the X-axis constraint keeps the extension arm parallel to
// the tube axis. Checked on the joints as solved, through FK.
TEST(PairAndSolve, ExtensionArmStaysParallelToTheTubeAxis) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube);
  const auto points =
      Frames(TubeRaster(tube, 1200, 1450, 0, kPi * 250 - 15, 15, 2), 25, true);
  const DualTrajectory tr = PairAndSolve(cell, points, Paper());
  double worst_rad = 0;
  for (const PairedPoint& pp : tr.points) {
    ASSERT_TRUE(pp.master.solved);
    const Eigen::Isometry3d X_CT =
        cell.X_CM * kinematics::ForwardKinematics(cell.master, pp.master.q) *
        cell.master_tool.X_FT;
    const Eigen::Vector3d bar_C =
        X_CT.linear() * cell.master_tool.bar_direction_T;
    const Eigen::Vector3d axis_C =
        PartPlacement(cell, pp.positioner_rad).linear() *
        Eigen::Vector3d::UnitZ();
    worst_rad = std::max(worst_rad,
                         std::acos(std::clamp(bar_C.dot(axis_C), -1.0, 1.0)));
    // The positioner turned the patch to face the slave.
    const Eigen::Vector3d n_C =
        PartPlacement(cell, pp.positioner_rad).linear() *
        pp.point.X_WP.linear().col(2);
    EXPECT_TRUE(n_C.isApprox(-Eigen::Vector3d::UnitX(), 1e-9));
  }
  EXPECT_LT(worst_rad, 1.0 * kPi / 180);
}

TEST(PairAndSolve, PositionerAngleIsContinuousAllRound) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube);
  const auto points =
      Frames(TubeRaster(tube, 1200, 1450, 0, kPi * 250 - 15, 15, 25), 25, true);
  const DualTrajectory tr = PairAndSolve(cell, points, Paper());
  for (std::size_t i = 1; i < tr.points.size(); ++i) {
    EXPECT_LT(
        std::abs(tr.points[i].positioner_rad - tr.points[i - 1].positioner_rad),
        15.0 / 125 + 1e-9);
  }
  EXPECT_NEAR(std::abs(tr.points.back().positioner_rad -
                       tr.points.front().positioner_rad),
              (kPi * 250 - 15 - 5) / 125, 0.1);
}

// A scan all the way round (2π less one pitch of travel) must fit the
// rotary axis' ±2π: the path's angles are centred on the axis' travel.
TEST(PairAndSolve, AScanAllRoundFitsThePositionerLimits) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube);
  const double pitch = 0.75;
  for (const double v0 : {0.0, 100.0, 392.7}) {
    const auto points = Frames(
        TubeRaster(tube, 1400, 1410, v0, v0 + kPi * 250 - pitch, pitch, 10), 25,
        true);
    const DualTrajectory tr = PairAndSolve(cell, points, Paper());
    double lo = 1e9, hi = -1e9;
    for (const auto& p : tr.points) {
      lo = std::min(lo, p.positioner_rad);
      hi = std::max(hi, p.positioner_rad);
    }
    EXPECT_GE(lo, cell.positioner.min_rad) << v0;
    EXPECT_LE(hi, cell.positioner.max_rad) << v0;
    EXPECT_NEAR(0.5 * (lo + hi), 0.0, kPi) << v0;
    // Whole turns change nothing: the tool poses still follow the points.
    const Eigen::Isometry3d X_CW =
        PartPlacement(cell, tr.points.back().positioner_rad);
    const Eigen::Vector3d n_C =
        X_CW.linear() * points.back().X_WP.linear().col(2);
    EXPECT_NEAR(n_C.dot(cell.patch_normal_C), 1.0, 1e-9);
  }
}

TEST(PairAndSolve, RejectsBadInputNamingTheField) {
  const CellModel cell = DualStaubliPreset(PaperBoxDimensions());
  EXPECT_THROW(PairAndSolve(cell, {}, Paper()), InvalidArgument);
  std::vector<ScanPoint> pts(3);
  for (auto& p : pts) p.thickness_mm = 12;
  pts[2].thickness_mm = 0;
  try {
    PairAndSolve(cell, pts, Paper());
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "points[2].thickness_mm");
  }
  pts[2].thickness_mm = 12;
  PairingOptions bad = Paper();
  bad.slave_water_path_mm = -1;
  try {
    PairAndSolve(cell, pts, bad);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "slave_water_path_mm");
  }
}

// In place: the pairs the caller filled with the points are solved as
// PairAndSolve solves a copy, also when they hold an earlier solution; the two
// arms solved on two threads give what one after the other gives.
TEST(PairAndSolve, InPlaceSolvesWhatTheCallerFilled) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube);
  const std::vector<ScanPoint> pts =
      Frames(TubeRaster(tube, 1200, 1300, 0, 60, 15, 2), 25, true);
  const DualTrajectory copy = PairAndSolve(cell, pts, Paper());
  DualTrajectory in_place;
  in_place.points.resize(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) {
    in_place.points[i].point = pts[i];
    // Left over from an earlier solution, wrong for this one.
    in_place.points[i].master.config_changed = true;
    in_place.points[i].slave.solved = true;
  }
  PairingOptions two_threads = Paper();
  two_threads.parallel = testing::ThreadPerTask(2);
  PairAndSolveInPlace(cell, &in_place, two_threads);
  ASSERT_EQ(in_place.points.size(), copy.points.size());
  EXPECT_EQ(in_place.master_roll_rad, copy.master_roll_rad);
  EXPECT_TRUE(in_place.master_config == copy.master_config);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const PairedPoint& a = in_place.points[i];
    const PairedPoint& b = copy.points[i];
    EXPECT_EQ(a.positioner_rad, b.positioner_rad) << i;
    EXPECT_TRUE(a.master.q == b.master.q) << i;
    EXPECT_TRUE(a.slave.q == b.slave.q) << i;
    EXPECT_EQ(a.master.config_changed, b.master.config_changed) << i;
    EXPECT_EQ(a.slave.solved, b.slave.solved) << i;
  }
  DualTrajectory empty;
  EXPECT_THROW(PairAndSolveInPlace(cell, &empty, Paper()), InvalidArgument);
}

// The path paired a block at a time (the scan planner's way) is
// PairAndSolve's, bit for bit, whatever the blocks: all round the tube (the
// positioner tracks each point, shifted by whole turns; the extension arm in
// the bore) and on a box wall (one positioner angle from the mean normal),
// the arms on two threads or one after the other.
TEST(PathPairing, BlocksOfAnySizeGivePairAndSolvesTrajectory) {
  const PartDimensions tube = PaperTubeDimensions();
  const PartDimensions box = PaperBoxDimensions();
  struct Case {
    const char* name;
    CellModel cell;
    std::vector<ScanPoint> points;
  };
  const Case cases[] = {
      {"tube", DualStaubliPreset(tube),
       Frames(TubeRaster(tube, 1200, 1260, 0, kPi * 250 - 15, 15, 3), 25,
              true)},
      {"box", DualStaubliPreset(box),
       Frames(testing::BoxWallRaster(box, "x-", 200, 300, 100, 200, 20, 2), 12,
              true)}};
  for (const Case& c : cases) {
    const std::size_t n = c.points.size();
    const DualTrajectory whole = PairAndSolve(c.cell, c.points, Paper());
    for (const std::size_t block :
         {std::size_t{1}, std::size_t{7}, std::size_t{500}, n}) {
      SCOPED_TRACE(::testing::Message() << c.name << ", blocks of " << block);
      PairingOptions options = Paper();
      if (block == 7) options.parallel = testing::ThreadPerTask(2);
      PathPairing pairing(c.cell, n, options);
      for (const ScanPoint& p : c.points) pairing.Survey(p);
      std::vector<PairedPoint> got(n);
      for (std::size_t first = 0; first < n; first += block) {
        const std::size_t m = std::min(block, n - first);
        for (std::size_t k = first; k < first + m; ++k)
          got[k].point = c.points[k];
        pairing.Solve(std::span(got).subspan(first, m));
      }
      const DualTrajectory& h = pairing.header();
      EXPECT_EQ(h.master_roll_rad, whole.master_roll_rad);
      EXPECT_EQ(h.slave_roll_rad, whole.slave_roll_rad);
      EXPECT_EQ(h.master_water_path_mm, whole.master_water_path_mm);
      EXPECT_EQ(h.slave_water_path_mm, whole.slave_water_path_mm);
      EXPECT_TRUE(h.master_config == whole.master_config);
      EXPECT_TRUE(h.slave_config == whole.slave_config);
      EXPECT_TRUE(h.points.empty());
      for (std::size_t i = 0; i < n; ++i) {
        const PairedPoint& a = got[i];
        const PairedPoint& b = whole.points[i];
        ASSERT_TRUE(a.positioner_rad == b.positioner_rad &&
                    a.master.q == b.master.q && a.slave.q == b.slave.q &&
                    a.master.config == b.master.config &&
                    a.slave.config == b.slave.config &&
                    a.master.solved == b.master.solved &&
                    a.slave.solved == b.slave.solved &&
                    a.master.reachable == b.master.reachable &&
                    a.master.wrist_held == b.master.wrist_held &&
                    a.slave.wrist_held == b.slave.wrist_held &&
                    a.master.config_changed == b.master.config_changed &&
                    a.slave.config_changed == b.slave.config_changed)
            << "point " << i;
        // The poses of a point given apart from its trajectory.
        for (const Robot r : {Robot::kMaster, Robot::kSlave}) {
          ASSERT_TRUE(ToolInW(h, a, r).matrix() ==
                      ToolInW(whole, i, r).matrix());
          ASSERT_TRUE(PosesOf(c.cell, h, a, r).X_BF.matrix() ==
                      PosesAt(c.cell, whole, i, r).X_BF.matrix());
        }
      }
    }
  }
}

// Used out of order, the pairing says so instead of solving a path it has
// not seen whole; a bad point is named by its index in the path.
TEST(PathPairing, SurveyFirstThenSolveTheWholePathOnce) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const std::vector<ScanPoint> pts =
      Frames(BoxWallMiddle(box, "x-", 20, 20), 12, true);
  ASSERT_GE(pts.size(), 3u);
  std::vector<PairedPoint> block(pts.size());
  for (std::size_t i = 0; i < pts.size(); ++i) block[i].point = pts[i];
  {
    PathPairing early(cell, pts.size(), Paper());
    early.Survey(pts[0]);
    EXPECT_THROW(early.Solve(std::span(block).first(1)), std::logic_error);
  }
  PathPairing pairing(cell, pts.size(), Paper());
  for (const ScanPoint& p : pts) pairing.Survey(p);
  EXPECT_THROW(pairing.Survey(pts[0]), std::logic_error);
  pairing.Solve(block);
  EXPECT_THROW(pairing.Solve(std::span(block).first(1)), std::logic_error);
  std::vector<ScanPoint> bad = pts;
  bad[2].thickness_mm = 0;
  PathPairing thin(cell, bad.size(), Paper());
  thin.Survey(bad[0]);
  thin.Survey(bad[1]);
  try {
    thin.Survey(bad[2]);
    ADD_FAILURE() << "a wall of 0 mm was taken";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "points[2].thickness_mm");
  }
  EXPECT_THROW(PathPairing(cell, 0, Paper()), InvalidArgument);
}

TEST(PairAndSolve, UnreachablePointsAreFlaggedNotThrown) {
  const PartDimensions box = PaperBoxDimensions();
  CellLayout far = DualStaubliLayout();
  far.slave_x_mm = -4000;
  const CellModel cell = DualStaubliPreset(box, MasterTool::kExtensionArm, far);
  const DualTrajectory tr = PairAndSolve(
      cell, Frames(BoxWallMiddle(box, "x-", 50, 50), 12, true), Paper());
  for (const PairedPoint& pp : tr.points) {
    EXPECT_FALSE(pp.slave.solved);
    EXPECT_FALSE(pp.slave.reachable);
    EXPECT_TRUE(pp.master.solved);
  }
}

TEST(MakeJointCurves, DegreesPerRobotPerJoint) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const DualTrajectory tr = PairAndSolve(
      cell, Frames(BoxWallMiddle(box, "x-", 20, 10), 12, true), Paper());
  const JointCurves c = MakeJointCurves(tr);
  ASSERT_EQ(c.index.size(), tr.points.size());
  for (int j = 0; j < 6; ++j) {
    ASSERT_EQ(c.master_deg[j].size(), tr.points.size());
    EXPECT_NEAR(c.master_deg[j][7], tr.points[7].master.q[j] * 180 / kPi,
                1e-12);
    EXPECT_NEAR(c.slave_deg[j][3], tr.points[3].slave.q[j] * 180 / kPi, 1e-12);
  }
}

}  // namespace
}  // namespace utcell::cell
