#include "engine/cell/clearance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "engine/cell/mesh_wall.h"
#include "tests/engine/cell/scan_fixtures.h"

namespace utcell::cell {
namespace {

// One box part, 100 mm a side at the origin: a capsule's clearance is its
// distance to the box less its radius, computed by hand.
PartGeometry Cube() {
  PartGeometry g;
  g.kind = PartKind::kPlate;
  g.boxes_W.push_back(
      {Eigen::Vector3d::Zero(), Eigen::Vector3d(100, 100, 100)});
  g.bounds_W = g.boxes_W.front();
  return g;
}

TEST(Clearance, ACapsulesClearanceToABoxIsItsDistanceLessItsRadius) {
  const PartGeometry cube = Cube();
  // Parallel to the top face, 30 mm above it, radius 5: 25 mm.
  const Capsule above{Eigen::Vector3d(10, 50, 130),
                      Eigen::Vector3d(90, 50, 130), 5};
  EXPECT_NEAR(CapsulePart(above, cube, 1e300), 25.0, 1e-9);
  // Past a corner: the distance from (100, 100, 100) to (110, 110, 110).
  const Capsule corner{Eigen::Vector3d(110, 110, 110),
                       Eigen::Vector3d(150, 150, 150), 2};
  EXPECT_NEAR(CapsulePart(corner, cube, 1e300), std::sqrt(300.0) - 2, 1e-9);
  // `best` caps the answer, and the bounded form never reports less than
  // the exact clearance.
  EXPECT_EQ(CapsulePart(above, cube, 10.0), 10.0);
  EXPECT_GE(CapsulePartBounded(above, cube, 10.0), 10.0);
  // Transformed moves both ends, keeps the radius.
  Eigen::Isometry3d up = Eigen::Isometry3d::Identity();
  up.translation() = Eigen::Vector3d(0, 0, 20);
  const Capsule higher = Transformed(up, above);
  EXPECT_EQ(higher.a.z(), 150);
  EXPECT_EQ(higher.radius_mm, 5);
  EXPECT_NEAR(CapsulePart(higher, cube, 1e300), 45.0, 1e-9);
}

// The seed's cell around its PMMA box: with the arms at their zero joints
// the robots are clear of the part, and a robot has its links' capsules and
// its tool's.
TEST(Clearance, TheSeedsCellAtZeroJointsIsClearOfTheBox) {
  PartDimensions box;
  box.kind = PartKind::kSemiEnclosedBox;
  box.length_mm = 520;
  box.width_mm = 500;
  box.height_mm = 400;
  box.thickness_mm = 12;
  const CellModel cell = DualStaubliPreset(box, MasterTool::kExtensionArm);
  std::array<Capsule, kMaxRobotCapsules> caps;
  const int n =
      RobotCapsules(cell, Robot::kMaster, kinematics::Joints::Zero(), &caps);
  EXPECT_GT(n, kArmCapsules);
  EXPECT_LE(n, kMaxRobotCapsules);
  for (const Robot r : {Robot::kMaster, Robot::kSlave}) {
    EXPECT_GT(RobotPartClearance(cell, r, cell::PartPlacement(cell, 0.0),
                                 kinematics::Joints::Zero()),
              0.0);
  }
}

// RobotCapsules (from ForwardKinematicsAndWrist) is, bit for bit, what the
// arm's capsules from ForwardKinematics and ArmCapsules's own sines and
// cosines, and the tool's capsules moved to the flange, were: both arms of
// the tube's cell at random joints, in their limits and several turns out.
TEST(Clearance, RobotCapsulesAreTheCapsulesFromForwardKinematicsBitForBit) {
  const CellModel cell =
      DualStaubliPreset(PaperTubeDimensions(), MasterTool::kExtensionArm);
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> turns(-12.0, 12.0);
  for (const Robot robot : {Robot::kMaster, Robot::kSlave}) {
    const bool master = robot == Robot::kMaster;
    const kinematics::OpwModel& m = master ? cell.master : cell.slave;
    const ArmGeometry& g = master ? cell.master_geometry : cell.slave_geometry;
    const Eigen::Isometry3d& X_CB = master ? cell.X_CM : cell.X_CS;
    const ToolModel& tool = master ? cell.master_tool : cell.slave_tool;
    for (int n = 0; n < 20000; ++n) {
      kinematics::Joints q;
      for (int i = 0; i < 6; ++i) {
        q[i] = n % 2 == 0 ? std::uniform_real_distribution<double>(
                                m.q_min_rad[i], m.q_max_rad[i])(rng)
                          : turns(rng);
      }
      std::array<Capsule, kMaxRobotCapsules> got;
      const int count = RobotCapsules(cell, robot, q, &got);
      const Eigen::Isometry3d X_BF = kinematics::ForwardKinematics(m, q);
      std::array<Capsule, kArmCapsules> links;
      ArmCapsules(m, g, X_CB, q, X_BF, &links);
      std::vector<Capsule> want(links.begin(), links.end());
      const Eigen::Isometry3d X_CF = X_CB * X_BF;
      for (const Capsule& c : tool.capsules_F)
        want.push_back(Transformed(X_CF, c));
      ASSERT_EQ(count, static_cast<int>(want.size()));
      for (int c = 0; c < count; ++c) {
        ASSERT_EQ(
            std::memcmp(got[c].a.data(), want[c].a.data(), 3 * sizeof(double)),
            0)
            << n << " capsule " << c;
        ASSERT_EQ(
            std::memcmp(got[c].b.data(), want[c].b.data(), 3 * sizeof(double)),
            0)
            << n << " capsule " << c;
        ASSERT_EQ(got[c].radius_mm, want[c].radius_mm);
      }
      // The overload on the pose, alone.
      std::array<Capsule, kArmCapsules> from_pose;
      ArmCapsules(m, g, X_CB, kinematics::ForwardKinematicsAndWrist(m, q),
                  &from_pose);
      for (int c = 0; c < kArmCapsules; ++c) {
        ASSERT_EQ(std::memcmp(from_pose[c].a.data(), links[c].a.data(),
                              3 * sizeof(double)),
                  0);
        ASSERT_EQ(std::memcmp(from_pose[c].b.data(), links[c].b.data(),
                              3 * sizeof(double)),
                  0);
      }
    }
  }
}

// A mesh part: the robots clear of the panel where the preset puts it, and a
// placement that puts the master's probe into the panel's wall is reported
// as a penetration.
TEST(Clearance, AToolPlacedIntoAMeshPartIsReported) {
  const PartDimensions panel = testing::CurvedPanelDimensions(5);
  const CellModel cell = DualStaubliPreset(panel, MasterTool::kExtensionArm);
  const kinematics::Joints q = kinematics::Joints::Zero();
  for (const Robot r : {Robot::kMaster, Robot::kSlave})
    EXPECT_GT(RobotPartClearance(cell, r, PartPlacement(cell, 0.0), q), 0.0);
  std::array<Capsule, kMaxRobotCapsules> caps;
  const int n = RobotCapsules(cell, Robot::kMaster, q, &caps);
  const Capsule& probe = caps[n - 1];  // the tool's last capsule: the probe
  // The mid-sheet point at the chart's centre, moved onto the probe's end.
  const parts::SurfacePoint centre = panel.mesh->Evaluate(0, 0);
  const Eigen::Vector3d mid_W = centre.p_W - 2.5 * centre.n_W;
  Eigen::Isometry3d X_CW = Eigen::Isometry3d::Identity();
  X_CW.translation() = probe.b - mid_W;
  // The probe's end on the mid-sheet: its depth is its radius and t/2.
  const Capsule probe_W = Transformed(X_CW.inverse(), probe);
  EXPECT_NEAR(CapsulePart(probe_W, cell.part_geometry, 1e300),
              -probe.radius_mm - 2.5, 1e-6);
  // The robot's least clearance is no more (the bar crosses the sheet too).
  const double d = RobotPartClearance(cell, Robot::kMaster, X_CW, q);
  EXPECT_LE(d, -probe.radius_mm - 2.5 + 1e-6);
}

}  // namespace
}  // namespace utcell::cell
