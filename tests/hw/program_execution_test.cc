#include "hw/program_execution.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <vector>

#include "engine/core/errors.h"
#include "engine/kinematics/staubli.h"

namespace utcell::hw {
namespace {

using kinematics::Joints;

// An RX160 with a 200 mm probe, at a comfortable start; targets are that
// TCP moved by offsets in the base (mm), solved on the start's branch.
class ProgramExecutionTest : public ::testing::Test {
 protected:
  ProgramExecutionTest() {
    model_ = kinematics::Rx160();
    q0_ << 0.1, 0.3, 1.4, -0.2, 0.7, 0.3;
    X_FT_ = Eigen::Isometry3d::Identity();
    X_FT_.translation() = Eigen::Vector3d(0, 0, 200);
    X_BT0_ = kinematics::ForwardKinematics(model_, q0_) * X_FT_;
  }
  ProgramMove Move(const Eigen::Vector3d& offset, MoveDescriptor m = {},
                   bool stop = false) const {
    ProgramMove move;
    move.X_BT = X_BT0_;
    move.X_BT.translation() += offset;
    move.X_FT = X_FT_;
    kinematics::SelectOptions opt;
    opt.config = kinematics::ConfigurationOf(model_, q0_);
    opt.wrist_hold_rad = 0;
    kinematics::IkSolutions ik;
    kinematics::Selection sel;
    EXPECT_TRUE(kinematics::InverseKinematicsNearest(
        model_, move.X_BT * X_FT_.inverse(), q0_, opt, &ik, &sel));
    move.q = sel.q;
    move.mdesc = m;
    move.stop = stop;
    return move;
  }
  ArmProgram Arm(std::vector<ProgramMove> moves,
                 std::vector<std::size_t> sync = {}) const {
    return {model_, std::move(moves), std::move(sync)};
  }
  Eigen::Vector3d Tcp(const Joints& q) const {
    return (kinematics::ForwardKinematics(model_, q) * X_FT_).translation();
  }
  static MoveDescriptor Scan(double leave = 1.0) {
    return {.tvel_mm_per_s = 50,
            .blend = BlendKind::kCartesian,
            .leave_mm = leave,
            .reach_mm = leave};
  }

  kinematics::OpwModel model_;
  Joints q0_;
  Eigen::Isometry3d X_FT_;
  Eigen::Isometry3d X_BT0_;
};

// One movel of 100 mm at tvel 50 mm/s, 1000 mm/s²: on the line within
// 1e-9 mm, at 50 mm/s between the ramps, L/v + v/a = 2.05 s in all.
TEST_F(ProgramExecutionTest, AMovelIsALineAtTvelBetweenItsRamps) {
  const Eigen::Vector3d dir = Eigen::Vector3d(1, 2, -0.5).normalized();
  const ArmProgram arm =
      Arm({Move({0, 0, 0}), Move(100 * dir, {.tvel_mm_per_s = 50})});
  const ExecutedPrograms x = ExecutePrograms(arm, arm, {});
  EXPECT_NEAR(x.duration_s, 100.0 / 50 + 50.0 / 1000, 1e-12);
  const Eigen::Vector3d p0 = X_BT0_.translation();
  double worst = 0;
  int cruising = 0;
  for (std::size_t i = 0; i < x.waypoints.size(); ++i) {
    const ExecutedWaypoint& w = x.waypoints[i];
    const Eigen::Vector3d p = Tcp(w.q_master);
    worst = std::max(worst, (p - p0).cross(dir).norm());
    // The orientation is the start's throughout (slerp of one rotation).
    const Eigen::Matrix3d R =
        (kinematics::ForwardKinematics(model_, w.q_master) * X_FT_).linear();
    EXPECT_LT((R - X_BT0_.linear()).norm(), 1e-9);
    if (i == 0) continue;
    const ExecutedWaypoint& a = x.waypoints[i - 1];
    const double speed = (p - Tcp(a.q_master)).norm() / (w.t_s - a.t_s);
    // Cruise: after the 0.05 s ramp, before the last one.
    if (a.t_s > 0.05 + 1e-9 && w.t_s < x.duration_s - 0.05 - 1e-9) {
      EXPECT_NEAR(speed, 50.0, 1e-6) << "at " << w.t_s;
      ++cruising;
    }
    EXPECT_LE(speed, 50.0 + 1e-6);
  }
  EXPECT_LT(worst, 1e-9);
  EXPECT_GT(cruising, 400);
  // Halfway between setpoints the joints are linear (the servo), not the
  // TCP: microns off the line, 0.2 mm apart.
  EXPECT_GT(x.max_line_off_mm, worst);
  EXPECT_LT(x.max_line_off_mm, 1e-4);
  // Setpoints at the 4 ms cycle (and the target's arrival).
  EXPECT_DOUBLE_EQ(x.waypoints[1].t_s, 0.004);
  EXPECT_EQ(x.waypoints.back().kind, WaypointKind::kTarget);
  EXPECT_DOUBLE_EQ(x.waypoints.back().t_s, x.duration_s);
  EXPECT_EQ(x.waypoints.back().move, 1u);
}

// A line as two collinear movels: one line at tvel when they blend (2L/v +
// v/a); two trapezoids when a waitEndMove follows the first (2 (L/v + v/a)),
// the arm at rest at the middle target.
TEST_F(ProgramExecutionTest, AWaitEndMoveStopsTheArmAtItsTarget) {
  const Eigen::Vector3d dir(0, 1, 0);
  const ExecutedPrograms blended = ExecutePrograms(
      Arm({Move({0, 0, 0}), Move(50 * dir, Scan()), Move(100 * dir, Scan())}),
      Arm({Move({0, 0, 0}), Move(50 * dir, Scan()), Move(100 * dir, Scan())}),
      {});
  EXPECT_NEAR(blended.duration_s, 100.0 / 50 + 50.0 / 1000, 1e-12);
  EXPECT_NEAR(blended.target_time_s[1], 0.025 + 1.0, 1e-12);
  const ArmProgram stopped = Arm(
      {Move({0, 0, 0}), Move(50 * dir, Scan(), true), Move(100 * dir, Scan())});
  const ExecutedPrograms x = ExecutePrograms(stopped, stopped, {});
  EXPECT_NEAR(x.duration_s, 2 * (50.0 / 50 + 50.0 / 1000), 1e-12);
  EXPECT_NEAR(x.target_time_s[1], 50.0 / 50 + 50.0 / 1000, 1e-12);
  // Around the stop the setpoints close in on the target.
  for (std::size_t i = 1; i < x.waypoints.size(); ++i) {
    const ExecutedWaypoint& w = x.waypoints[i];
    if (std::abs(w.t_s - x.target_time_s[1]) < 0.0041) {
      const double speed =
          (Tcp(w.q_master) - Tcp(x.waypoints[i - 1].q_master)).norm() /
          (w.t_s - x.waypoints[i - 1].t_s);
      EXPECT_LT(speed, 4.1) << "at " << w.t_s;  // a·t within a cycle
    }
  }
  // Blend off stops too.
  MoveDescriptor off = Scan();
  off.blend = BlendKind::kOff;
  const ArmProgram no_blend =
      Arm({Move({0, 0, 0}), Move(50 * dir, off), Move(100 * dir, Scan())});
  EXPECT_NEAR(ExecutePrograms(no_blend, no_blend, {}).duration_s, x.duration_s,
              1e-12);
}

// A right-angle corner blended with leave = reach = 5 mm: the path passes
// the corner at leave·sin(θ/2)/2 (the quadratic blend), and stays on the
// lines outside the blend.
TEST_F(ProgramExecutionTest, ABlendPassesTheCornerAtTheHandFormula) {
  const Eigen::Vector3d p0(0, 0, 0), p1(5, 0, 0), p2(5, 5, 0);
  EXPECT_NEAR((BlendPoint(p0, p1, p2, 0.5) - p1).norm(),
              5 * std::sin(M_PI / 4) / 2, 1e-12);
  EXPECT_EQ(BlendPoint(p0, p1, p2, 0), p0);
  EXPECT_EQ(BlendPoint(p0, p1, p2, 1), p2);

  const double d = 5;
  const ArmProgram arm = Arm(
      {Move({0, 0, 0}), Move({60, 0, 0}, Scan(d)), Move({60, 60, 0}, Scan(d))});
  const ExecutedPrograms x = ExecutePrograms(arm, arm, {});
  const Eigen::Vector3d corner =
      X_BT0_.translation() + Eigen::Vector3d(60, 0, 0);
  double nearest = 1e9;
  for (const ExecutedWaypoint& w : x.waypoints)
    nearest = std::min(nearest, (Tcp(w.q_master) - corner).norm());
  EXPECT_NEAR(nearest, d * std::sin(M_PI / 4) / 2, 0.002);
  EXPECT_LT(x.max_line_off_mm, 1e-4);  // halfway between setpoints
  // Faster than two stops: it does not come to rest at the corner.
  EXPECT_LT(x.duration_s, 2 * (60.0 / 50 + 50.0 / 1000) - 0.04);
  // The target's pass is a waypoint of its own, on the blend's middle.
  bool passed = false;
  for (const ExecutedWaypoint& w : x.waypoints) {
    if (w.kind == WaypointKind::kTarget && w.move == 1) {
      passed = true;
      EXPECT_NEAR((Tcp(w.q_master) - corner).norm(), d * std::sin(M_PI / 4) / 2,
                  1e-3);
    }
  }
  EXPECT_TRUE(passed);
}

// The handshake: the master's first line is half the slave's, so it holds
// at the handshake until the slave arrives; both start the next move then.
TEST_F(ProgramExecutionTest, TheArmArrivingFirstHoldsAtTheHandshake) {
  const MoveDescriptor m{.tvel_mm_per_s = 50};
  const ArmProgram master = Arm(
      {Move({0, 0, 0}), Move({0, 50, 0}, m, true), Move({0, 100, 0}, m)}, {1});
  const ArmProgram slave = Arm(
      {Move({0, 0, 0}), Move({0, 100, 0}, m, true), Move({0, 150, 0}, m)}, {1});
  const ExecutedPrograms x = ExecutePrograms(master, slave, {});
  const double line = 0.05;  // v/a
  EXPECT_EQ(x.holds, 1u);
  EXPECT_NEAR(x.max_hold_s, (100.0 / 50 + line) - (50.0 / 50 + line), 1e-12);
  EXPECT_NEAR(x.duration_s, (100.0 / 50 + line) + (50.0 / 50 + line), 1e-12);
  bool departed = false;
  for (const ExecutedWaypoint& w : x.waypoints) {
    if (w.t_s > 1.05 + 1e-9 && w.t_s < 2.05 - 1e-9) {
      EXPECT_EQ(w.kind, WaypointKind::kHold) << w.t_s;
      EXPECT_LT((Tcp(w.q_master) - Tcp(master.moves[1].q)).norm(), 1e-9);
    }
    if (w.kind == WaypointKind::kDeparture) {
      departed = true;
      EXPECT_NEAR(w.t_s, 2.05, 1e-12);
      EXPECT_LT((Tcp(w.q_slave) - Tcp(slave.moves[1].q)).norm(), 1e-9);
    }
  }
  EXPECT_TRUE(departed);
  EXPECT_THROW(ExecutePrograms(master, Arm(slave.moves), {}), InvalidArgument);
}

// A movel that only turns the tool takes its turn at rvel (after the ramps
// of its pseudo-length turn · tvel / rvel); a descriptor without speed is
// refused, naming the arm.
TEST_F(ProgramExecutionTest, AReorientationRunsAtRvelAndBadSpeedsAreRefused) {
  ProgramMove turned =
      Move({0, 0, 0}, {.tvel_mm_per_s = 50, .rvel_deg_per_s = 10});
  turned.X_BT.linear() =
      X_BT0_.linear() *
      Eigen::AngleAxisd(20 * M_PI / 180, Eigen::Vector3d::UnitX()).matrix();
  kinematics::SelectOptions opt;
  opt.config = kinematics::ConfigurationOf(model_, q0_);
  opt.wrist_hold_rad = 0;
  kinematics::IkSolutions ik;
  kinematics::Selection sel;
  ASSERT_TRUE(kinematics::InverseKinematicsNearest(
      model_, turned.X_BT * X_FT_.inverse(), q0_, opt, &ik, &sel));
  turned.q = sel.q;
  const ArmProgram arm = Arm({Move({0, 0, 0}), turned});
  const ExecutedPrograms x = ExecutePrograms(arm, arm, {});
  // 20° at 10°/s: a pseudo-length of 100 mm at 50 mm/s, 2 s + v/a.
  EXPECT_NEAR(x.duration_s, 2.0 + 0.05, 1e-9);
  for (const ExecutedWaypoint& w : x.waypoints)
    EXPECT_LT((Tcp(w.q_master) - X_BT0_.translation()).norm(), 1e-9);
  ArmProgram slow = arm;
  slow.moves[1].mdesc.rvel_deg_per_s = 1e-9;  // 2e10 s
  EXPECT_THROW(ExecutePrograms(slow, slow, {}), InvalidArgument);
  ArmProgram bad = arm;
  bad.moves[1].mdesc.tvel_mm_per_s = 0;
  try {
    ExecutePrograms(arm, bad, {});
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "slave");
  }
}

// Through a WaypointStream: the setpoints at their own times, the gate on
// between targets of one line, a record expected per target on a line.
TEST_F(ProgramExecutionTest, TheStreamTakesTheSetpointsAtTheirTimes) {
  const ArmProgram arm =
      Arm({Move({0, 0, 0}), Move({0, 10, 0}, Scan()), Move({0, 20, 0}, Scan()),
           Move({0, 30, 0}, Scan(), true), Move({0, 40, 0}, Scan())});
  auto x =
      std::make_shared<const ExecutedPrograms>(ExecutePrograms(arm, arm, {}));
  std::vector<PlannedPoint> targets(5);
  for (int i = 0; i < 5; ++i) {
    targets[i].u_mm = 10.0 * i;
    targets[i].line = i >= 1 && i <= 3 ? 0 : -1;
    targets[i].acquire = targets[i].line >= 0;
  }
  auto source = std::make_shared<ExecutedPointSource>(
      x, std::make_shared<VectorPointSource>(targets));
  PlannedMotion kin;
  kin.master_model = kin.slave_model = model_;
  kin.X_FMTM = kin.X_FSTS = X_FT_;
  WaypointStream stream(kin, {}, *source);
  StreamedWaypoint w;
  std::size_t i = 0;
  int gated = 0;
  while (stream.Next(&w)) {
    EXPECT_EQ(w.t_s, x->waypoints[i].t_s);
    EXPECT_TRUE(w.timed);
    if (w.line_output == 0) {
      ++gated;
      EXPECT_GE(w.surface.u_mm, 10.0 - 1e-9);
      EXPECT_LE(w.surface.u_mm, 30.0 + 1e-9);
    }
    ++i;
  }
  EXPECT_EQ(i, x->waypoints.size());
  EXPECT_GT(gated, 0);
  EXPECT_EQ(stream.expected_records(), 3u);
  const ProgramSurvey survey = SurveyPrograms(kin, {}, *source);
  EXPECT_EQ(survey.duration_s, x->duration_s);
}

}  // namespace
}  // namespace utcell::hw
