#include "hw/emulated_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "engine/core/errors.h"
#include "engine/kinematics/staubli.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

ProgramPair Programs() {
  testing::ScanSpec spec;
  spec.length_u_mm = 10.0;
  spec.length_v_mm = 0.5;
  return BuildPrograms(testing::MakePlan(spec));
}

TEST(EmulatedControllerTest, FollowsTheTimingLawOnItsCycle) {
  const ProgramPair p = Programs();
  EmulatedStaubliController c("master", kinematics::Rx160());
  EXPECT_EQ(c.Status(0.0).state, ControllerState::kIdle);
  c.Load(p.master);
  EXPECT_EQ(c.Status(0.0).state, ControllerState::kLoaded);
  c.Start(1.0);
  const TimingLaw& law = c.timing();
  // At a cycle instant the setpoint is the timing law's.
  EXPECT_NEAR(c.PathAtTime(1.0 + 0.1), law.PathAt(0.1), 1e-12);
  // Between cycles: linear in the path parameter.
  EXPECT_NEAR(c.PathAtTime(1.102), 0.5 * (law.PathAt(0.1) + law.PathAt(0.104)),
              1e-12);
  EXPECT_TRUE(c.EncoderJoints(1.102).isApprox(
      law.JointsAtPath(c.program(), c.PathAtTime(1.102))));
  EXPECT_EQ(c.Status(1.1).state, ControllerState::kRunning);
  EXPECT_EQ(c.LineOutput(1.1), 0);
  EXPECT_EQ(c.Status(1.0 + law.duration_s() + 0.01).state,
            ControllerState::kFinished);
  EXPECT_TRUE(c.EncoderJoints(100.0).isApprox(p.master.q.back()));
}

// Load(shared_ptr) keeps the caller's program instead of a copy; a Load of
// that same object reuses it (and its timing law) and still restarts the
// controller; any other object is copied. The motion is the same either way.
TEST(EmulatedControllerTest, SharedProgramIsNotCopied) {
  const auto p = std::make_shared<const ProgramPair>(Programs());
  const std::shared_ptr<const MotionProgram> master(p, &p->master);
  EmulatedStaubliController shared("master", kinematics::Rx160());
  EmulatedStaubliController copied("master", kinematics::Rx160());
  shared.Load(master);
  copied.Load(p->master);
  EXPECT_EQ(&shared.program(), &p->master);
  EXPECT_NE(&copied.program(), &p->master);
  EXPECT_EQ(master.use_count(), 3);  // p, master, the controller
  shared.Start(0.5);
  shared.Load(p->master);  // the same object: reused
  EXPECT_EQ(&shared.program(), &p->master);
  EXPECT_EQ(shared.Status(1.0).state, ControllerState::kLoaded);
  shared.Start(1.0);
  copied.Start(1.0);
  for (double t = 1.0; t < 1.0 + copied.timing().duration_s(); t += 0.0371) {
    EXPECT_TRUE(shared.EncoderJoints(t) == copied.EncoderJoints(t)) << t;
    EXPECT_EQ(shared.LineOutput(t), copied.LineOutput(t)) << t;
  }
  // A copy of the program is another object: copied, not shared.
  const MotionProgram other = p->master;
  shared.Load(other);
  EXPECT_NE(&shared.program(), &other);
  EXPECT_NE(&shared.program(), &p->master);
  EXPECT_EQ(master.use_count(), 2);
  EXPECT_TRUE(shared.program().q == other.q);
  EXPECT_THROW(shared.Load(std::shared_ptr<const MotionProgram>()),
               utcell::InvalidArgument);
  // A bad shared program is refused like a copied one.
  auto bad = std::make_shared<MotionProgram>(p->master);
  bad->s_mm[1] = bad->s_mm[0];
  EXPECT_THROW(shared.Load(std::shared_ptr<const MotionProgram>(bad)),
               utcell::InvalidArgument);
}

// Load(program, &timing) keeps a copy of the given law that shares its
// profile (one per ProgramPair instead of one per controller); the motion is
// the one the controller's own law gives. A law of another waypoint count is
// refused.
TEST(EmulatedControllerTest, ASharedTimingLawIsNotRebuilt) {
  const auto p = std::make_shared<const ProgramPair>(Programs());
  const TimingLaw law(p->master);
  EmulatedStaubliController shared("master", kinematics::Rx160());
  EmulatedStaubliController own("master", kinematics::Rx160());
  shared.Load(std::shared_ptr<const MotionProgram>(p, &p->master), &law);
  own.Load(std::shared_ptr<const MotionProgram>(p, &p->master));
  EXPECT_TRUE(shared.timing().SharesProfileWith(law));
  EXPECT_FALSE(own.timing().SharesProfileWith(law));
  // The same object loaded again (RunAcquisition does) keeps the law.
  shared.Load(p->master);
  EXPECT_TRUE(shared.timing().SharesProfileWith(law));
  shared.Start(0.25);
  own.Start(0.25);
  for (double t = 0.25; t < 0.25 + law.duration_s(); t += 0.0313)
    EXPECT_TRUE(shared.EncoderJoints(t) == own.EncoderJoints(t)) << t;
  // The slave program has the master's path parameter and speeds.
  EmulatedStaubliController slave("slave", kinematics::Tx90Xl());
  slave.Load(std::shared_ptr<const MotionProgram>(p, &p->slave), &law);
  EXPECT_TRUE(slave.timing().SharesProfileWith(law));

  MotionProgram shorter = p->master;
  shorter.q.pop_back();
  shorter.s_mm.pop_back();
  shorter.pass_speed_mm_per_s.pop_back();
  shorter.pass_speed_mm_per_s.back() = 0.0;
  shorter.segment_speed_mm_per_s.pop_back();
  shorter.line_output.pop_back();
  MotionProgram stretched = p->master;  // as many waypoints, a longer path
  for (double& s : stretched.s_mm) s *= 1.5;
  for (const MotionProgram& other : {shorter, stretched}) {
    try {
      shared.Load(std::make_shared<const MotionProgram>(other), &law);
      FAIL() << "a law of another program was taken";
    } catch (const utcell::InvalidArgument& e) {
      EXPECT_EQ(e.field(), "timing");
    }
  }
}

TEST(EmulatedControllerTest, StartLatencyDelaysTheProgram) {
  const ProgramPair p = Programs();
  EmulatedStaubliController master("m", kinematics::Tx90Xl());
  ControllerEmulation e;
  e.start_latency_s = 0.008;  // two cycles
  EmulatedStaubliController slave("s", kinematics::Tx90Xl(), e);
  master.Load(p.slave);
  slave.Load(p.slave);
  master.Start(0.0);
  slave.Start(0.0);
  for (double t : {0.05, 0.1234, 0.2}) {
    EXPECT_NEAR(slave.PathAtTime(t), master.PathAtTime(t - 0.008), 1e-12);
  }
}

TEST(EmulatedControllerTest, StopAtWaypointFaultsAndHolds) {
  const ProgramPair p = Programs();
  ControllerEmulation e;
  e.stop_at_waypoint = 7;
  EmulatedStaubliController c("master", kinematics::Rx160(), e);
  c.Load(p.master);
  c.Start(0.0);
  const double t_stop = c.timing().TimeAtWaypoint(7);
  EXPECT_EQ(c.Status(t_stop - 0.01).state, ControllerState::kRunning);
  const ControllerStatus st = c.Status(t_stop + 0.01);
  EXPECT_EQ(st.state, ControllerState::kFaulted);
  EXPECT_NE(st.fault.find("point 7"), std::string::npos);
  EXPECT_NEAR(st.fault_time_s, t_stop, 0.004 + 1e-9);
  EXPECT_NEAR(c.PathAtTime(t_stop + 5.0), p.master.s_mm[7], 1e-9);
  EXPECT_TRUE(c.EncoderJoints(t_stop + 5.0).isApprox(p.master.q[7]));
}

TEST(EmulatedControllerTest, PauseFreezesAndStopHolds) {
  const ProgramPair p = Programs();
  EmulatedStaubliController c("master", kinematics::Rx160());
  c.Load(p.master);
  c.Start(0.0);
  c.Pause(0.1);
  EXPECT_EQ(c.Status(0.2).state, ControllerState::kPaused);
  EXPECT_NEAR(c.PathAtTime(0.3), c.PathAtTime(0.104), 1e-12);
  c.Resume(0.5);
  EXPECT_NEAR(c.PathAtTime(0.6), c.timing().PathAt(0.2), 1e-9);
  c.Stop(0.7);
  EXPECT_EQ(c.Status(0.8).state, ControllerState::kStopped);
  EXPECT_NEAR(c.PathAtTime(2.0), c.PathAtTime(0.704), 1e-12);
}

// Each thread keeps the setpoints it computed last, keyed by the
// controller's state: every state change (Load, Start, Pause, Resume, Stop)
// must show at once, one controller must never answer for another, and
// another thread must see the same values. The reference for each state is a
// fresh controller brought to it without having been asked anything before.
TEST(EmulatedControllerTest, SetpointsFollowEveryStateChange) {
  const ProgramPair p = Programs();
  testing::ScanSpec wider;
  wider.length_u_mm = 14.0;
  const ProgramPair q = BuildPrograms(testing::MakePlan(wider));
  const kinematics::OpwModel arm = kinematics::Rx160();
  // Cycles in the middle of the program, where every change moves the arm.
  EmulatedStaubliController c("master", arm);
  c.Load(p.master);
  const double mid_s = 0.5 * c.timing().duration_s();
  const auto k = static_cast<std::int64_t>(mid_s / 0.004);
  ASSERT_GT(k, 20);
  // Each step changes the state; after each, c must answer as a controller
  // that went through the same steps fresh, and differently from before.
  using Step = std::function<void(EmulatedStaubliController&)>;
  const std::vector<Step> steps = {[](auto& r) { r.Start(0.0); },
                                   [&](auto& r) { r.Pause(0.25 * mid_s); },
                                   [&](auto& r) { r.Resume(0.5 * mid_s); },
                                   [&](auto& r) { r.Stop(0.75 * mid_s); }};
  std::vector<double> seen;
  for (std::size_t i = 0; i < steps.size(); ++i) {
    steps[i](c);
    const double now = c.SetpointPath(k);
    EmulatedStaubliController fresh("master", arm);
    fresh.Load(p.master);
    for (std::size_t j = 0; j <= i; ++j) steps[j](fresh);
    EXPECT_EQ(now, fresh.SetpointPath(k)) << "after step " << i;
    EXPECT_EQ(c.SetpointPath(k), now) << "asked again after step " << i;
    if (i > 0) {
      EXPECT_NE(now, seen.back()) << "step " << i << " moved nothing";
    }
    seen.push_back(now);
  }
  const double running = seen.front();

  // Another program: the old setpoints are not served.
  c.Load(q.master);
  c.Start(0.0);
  const double other = c.SetpointPath(k);
  EXPECT_NE(other, running);

  // Two controllers asked in turn for the same cycles on one thread.
  EmulatedStaubliController d("master", arm);
  d.Load(p.master);
  d.Start(0.0);
  std::vector<double> want_c, want_d;
  for (std::int64_t j = k - 6; j <= k + 6; ++j) {
    EmulatedStaubliController rc("master", arm), rd("master", arm);
    rc.Load(q.master);
    rc.Start(0.0);
    rd.Load(p.master);
    rd.Start(0.0);
    want_c.push_back(rc.SetpointPath(j));
    want_d.push_back(rd.SetpointPath(j));
  }
  for (int round = 0; round < 3; ++round) {
    for (std::int64_t j = k - 6; j <= k + 6; ++j) {
      const auto i = static_cast<std::size_t>(j - (k - 6));
      EXPECT_EQ(c.SetpointPath(j), want_c[i]) << j;
      EXPECT_EQ(d.SetpointPath(j), want_d[i]) << j;
      EXPECT_NE(want_c[i], want_d[i]) << j;
    }
  }
  EXPECT_EQ(d.SetpointPath(k), running);

  // Another thread computes its own and finds the same.
  double from_thread = 0.0;
  std::thread([&] { from_thread = c.SetpointPath(k); }).join();
  EXPECT_EQ(from_thread, other);
}

TEST(EmulatedControllerTest, LoadChecksTheArmsLimits) {
  ProgramPair p = Programs();
  EmulatedStaubliController c("master", kinematics::Rx160());
  EXPECT_THROW(c.Start(0.0), Infeasible);
  p.master.q[2][1] = 3.0;
  EXPECT_THROW(c.Load(p.master), Infeasible);
  p = Programs();
  p.master.segment_speed_mm_per_s[3] = 1e6;
  EXPECT_THROW(c.Load(p.master), Infeasible);
  p = Programs();
  p.master.s_mm[4] = p.master.s_mm[3];
  EXPECT_THROW(c.Load(p.master), InvalidArgument);
  EXPECT_THROW(EmulatedStaubliController("x", kinematics::Rx160(),
                                         ControllerEmulation{.cycle_s = 0.0}),
               InvalidArgument);
}

TEST(EmulatedControllerTest, DrivesTheExternalAxisAlongThePath) {
  const PlannedMotion plan = testing::MakeTurningPlan(40.0, 0.0125, 21);
  const ProgramPair p = BuildPrograms(plan);
  EmulatedStaubliController c("master", kinematics::Rx160(), {},
                              plan.positioner);
  EXPECT_EQ(c.EncoderExternal(0.0), 0.0);  // nothing loaded
  c.Load(p.master);
  c.Start(0.0);
  const TimingLaw& law = c.timing();
  for (double t : {0.0, 0.05, 0.1, 0.1234, 0.2}) {
    const double s = c.PathAtTime(t);
    EXPECT_NEAR(c.EncoderExternal(t), law.ExternalAtPath(c.program(), s),
                1e-15);
    // Linear in the path parameter: θ = s / chord · step.
    const double chord = 2.0 * 40.0 * std::sin(0.5 * 0.0125);
    EXPECT_NEAR(c.EncoderExternal(t), s / chord * 0.0125, 1e-12);
  }
  EXPECT_NEAR(c.EncoderExternal(100.0), 20 * 0.0125, 1e-15);
  // Without an axis the readout is 0.
  EmulatedStaubliController slave("slave", kinematics::Tx90Xl());
  slave.Load(p.slave);
  slave.Start(0.0);
  EXPECT_EQ(slave.EncoderExternal(0.1), 0.0);
}

TEST(EmulatedControllerTest, LoadChecksTheExternalAxis) {
  const PlannedMotion plan = testing::MakeTurningPlan(40.0, 0.0125, 21);
  const ProgramPair p = BuildPrograms(plan);
  EmulatedStaubliController with_axis("master", kinematics::Rx160(), {},
                                      plan.positioner);
  EmulatedStaubliController without("master", kinematics::Rx160());
  // The program and the controller must agree on the axis.
  try {
    without.Load(p.master);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "external_rad");
  }
  MotionProgram bare = p.master;
  bare.external_rad.clear();
  EXPECT_THROW(with_axis.Load(bare), InvalidArgument);
  // Beyond the axis limits.
  MotionProgram far = p.master;
  far.external_rad[6] = 7.0;
  try {
    with_axis.Load(far);
    ADD_FAILURE();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "external_rad[6]");
  }
  // Faster than the axis: 0.0125 rad over a 0.5 mm chord at 100 mm/s is
  // 2.5 rad/s, above 90°/s.
  MotionProgram fast = p.master;
  fast.segment_speed_mm_per_s[4] = 100.0;
  try {
    with_axis.Load(fast);
    ADD_FAILURE();
  } catch (const Infeasible& e) {
    EXPECT_EQ(e.field(), "segment_speed_mm_per_s[4]");
    EXPECT_NE(std::string(e.what()).find("external axis"), std::string::npos);
  }
  PositionerAxis bad;
  bad.max_speed_rad_per_s = -1.0;
  EXPECT_THROW(EmulatedStaubliController("x", kinematics::Rx160(), {}, bad),
               InvalidArgument);
}

}  // namespace
}  // namespace utcell::hw

namespace utcell::hw {
namespace {

// A controller running a streamed program reads as one running the whole
// program: encoders, status, line output, setpoints, with a start latency
// and per-cycle jitter, releasing what it has passed; a mismatched model or
// axis is refused.
TEST(EmulatedControllerTest, AStreamedProgramReadsAsTheWholeProgram) {
  testing::ScanSpec spec;
  spec.length_u_mm = 30.0;
  spec.length_v_mm = 2.0;
  PlannedMotion m = testing::MakePlan(spec);
  const ProgramPair p = BuildPrograms(m);
  auto source = std::make_shared<VectorPointSource>(m.points);
  m.points.clear();
  auto window = std::make_shared<ProgramWindow>(m, MotionLimits{}, source,
                                                SurveyPrograms(m, {}, *source));
  ControllerEmulation emu;
  emu.start_latency_s = 0.006;
  emu.cycle_jitter_s = 0.0005;
  emu.seed = 11;
  emu.stop_at_waypoint = 100;
  EmulatedStaubliController whole("slave", kinematics::Tx90Xl(), emu);
  EmulatedStaubliController streamed("slave", kinematics::Tx90Xl(), emu);
  whole.Load(p.slave);
  streamed.Load(window, ProgramArm::kSlave);
  EXPECT_EQ(streamed.window(), window.get());
  EXPECT_EQ(streamed.waypoints(), p.slave.q.size());
  whole.Start(0.5);
  streamed.Start(0.5);
  EXPECT_EQ(whole.MotionEndS(), streamed.MotionEndS());
  for (double t = 0.0; t < whole.MotionEndS() + 0.2; t += 0.0013) {
    ASSERT_TRUE(whole.EncoderJoints(t) == streamed.EncoderJoints(t)) << t;
    ASSERT_EQ(whole.PathAtTime(t), streamed.PathAtTime(t)) << t;
    ASSERT_EQ(whole.LineOutput(t), streamed.LineOutput(t)) << t;
    const ControllerStatus a = whole.Status(t), b = streamed.Status(t);
    ASSERT_EQ(a.state, b.state) << t;
    ASSERT_EQ(a.position.segment, b.position.segment) << t;
    ASSERT_EQ(a.position.fraction, b.position.fraction) << t;
    streamed.ReleaseBefore(t);
  }
  EXPECT_EQ(streamed.Status(10.0).state, ControllerState::kFaulted);
  EXPECT_LT(window->max_held(), p.slave.q.size());
  // The window was checked for the TX90XL slave and no external axis.
  EmulatedStaubliController rx("slave", kinematics::Rx160());
  EXPECT_THROW(rx.Load(window, ProgramArm::kSlave), InvalidArgument);
  EmulatedStaubliController with_axis("slave", kinematics::Tx90Xl(), {},
                                      PositionerAxis{});
  EXPECT_THROW(with_axis.Load(window, ProgramArm::kSlave), InvalidArgument);
  EXPECT_THROW(streamed.Load(nullptr, ProgramArm::kSlave), InvalidArgument);
  // Loaded again, the controller stops holding the window at its old place:
  // another reader's release drops the waypoints it had passed.
  auto again = std::make_shared<ProgramWindow>(m, MotionLimits{}, source,
                                               SurveyPrograms(m, {}, *source));
  EmulatedStaubliController other("slave", kinematics::Tx90Xl());
  other.Load(again, ProgramArm::kSlave);
  const int reader = again->AddReader();
  again->PathAt(reader, 0.9 * again->duration_s());
  other.Load(p.slave);
  EXPECT_EQ(other.window(), nullptr);
  again->Release(reader, 0.9 * again->duration_s());
  EXPECT_LT(again->held(), again->waypoints() / 2);
}

}  // namespace
}  // namespace utcell::hw
