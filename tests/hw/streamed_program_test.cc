#include "hw/streamed_program.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <vector>

#include "engine/core/errors.h"
#include "hw/acquisition.h"
#include "hw/cell_plan.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

using testing::MakePlan;
using testing::ScanSpec;

PlannedMotion Box(double length_u_mm, double length_v_mm, double pitch_mm,
                  double speed_mm_per_s = 50.0) {
  ScanSpec spec;
  spec.length_u_mm = length_u_mm;
  spec.length_v_mm = length_v_mm;
  spec.pitch_mm = pitch_mm;
  spec.speed_mm_per_s = speed_mm_per_s;
  return MakePlan(spec);
}

PlannedMotion Kinematics(PlannedMotion m) {
  m.points.clear();
  return m;
}

// Records a fault-free run gives, counted from the points directly.
std::uint64_t ExpectedRecords(const std::vector<PlannedPoint>& p) {
  std::uint64_t n = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    if (!p[i].acquire || p[i].line < 0) continue;
    const bool prev = i > 0 && p[i - 1].acquire && p[i - 1].line == p[i].line;
    const bool next =
        i + 1 < p.size() && p[i + 1].acquire && p[i + 1].line == p[i].line;
    n += prev || next;
  }
  return n;
}

// Every waypoint of the stream is BuildPrograms' and TimingLaw's, bit for
// bit, and the survey gives the whole program's duration and counts.
void ExpectStreamIsWholeProgram(const PlannedMotion& m,
                                const MotionLimits& limits = {}) {
  const ProgramPair programs = BuildPrograms(m, limits);
  const TimingLaw law(programs.master);
  const PlannedMotion kin = Kinematics(m);
  VectorPointSource source(m.points);
  WaypointStream stream(kin, limits, source);
  ASSERT_EQ(stream.size(), m.points.size());
  StreamedWaypoint w;
  std::size_t i = 0;
  const std::size_t n = m.points.size();
  while (stream.Next(&w)) {
    ASSERT_LT(i, n);
    EXPECT_TRUE(w.q_master == programs.master.q[i]) << i;
    EXPECT_TRUE(w.q_slave == programs.slave.q[i]) << i;
    EXPECT_EQ(w.external_rad, programs.master.external_rad.empty()
                                  ? 0.0
                                  : programs.master.external_rad[i])
        << i;
    EXPECT_EQ(w.s_mm, programs.master.s_mm[i]) << i;
    EXPECT_EQ(w.t_s, law.TimeAtWaypoint(static_cast<int>(i))) << i;
    if (i + 1 < n) {
      EXPECT_EQ(w.segment_speed_mm_per_s,
                programs.master.segment_speed_mm_per_s[i])
          << i;
      EXPECT_EQ(w.line_output, programs.master.line_output[i]) << i;
    }
    EXPECT_EQ(w.surface.line, m.points[i].line);
    EXPECT_EQ(w.surface.u_mm, m.points[i].u_mm);
    EXPECT_EQ(w.surface.v_mm, m.points[i].v_mm);
    ++i;
  }
  EXPECT_EQ(i, n);
  EXPECT_FALSE(stream.Next(&w));
  EXPECT_EQ(stream.speed_limited_segments(), programs.speed_limited_segments);
  EXPECT_EQ(stream.expected_records(), ExpectedRecords(m.points));
  VectorPointSource again(m.points);
  const ProgramSurvey survey = SurveyPrograms(kin, limits, again);
  EXPECT_EQ(survey.waypoints, n);
  EXPECT_EQ(survey.duration_s, law.duration_s());
  EXPECT_EQ(survey.last_path_mm, programs.master.s_mm.back());
  EXPECT_EQ(survey.speed_limited_segments, programs.speed_limited_segments);
}

TEST(WaypointStreamTest, TheWaypointsAreBuildProgramsAndTimingLawBitForBit) {
  // A zigzag raster: corners, lines, line changes.
  ExpectStreamIsWholeProgram(Box(20.0, 3.0, 0.5));
  // Points 20 µm apart: a deceleration spans about 60 of them, so the
  // backward pass needs a long lookahead before anything is final.
  ExpectStreamIsWholeProgram(Box(4.0, 0.04, 0.02));
  // No blending: the arm stops at every corner (pass speed 0).
  MotionLimits sharp;
  sharp.blend_mm = 0.0;
  ExpectStreamIsWholeProgram(Box(10.0, 2.0, 0.5), sharp);
  // Fast enough that the joint speed limits slow some segments.
  ExpectStreamIsWholeProgram(Box(10.0, 2.0, 0.5, 5000.0));
  // The part turning on the positioner (the master's external axis).
  ExpectStreamIsWholeProgram(testing::MakeTurningPlan(200.0, 0.002, 400));
  // Two points: the shortest program.
  ExpectStreamIsWholeProgram(Box(0.5, 0.0, 0.5));
}

TEST(WaypointStreamTest, ItHoldsAFewWaypointsAheadHoweverLongThePlan) {
  for (const double length : {20.0, 80.0}) {
    const PlannedMotion m = Box(length, 2.0, 0.5);
    const PlannedMotion kin = Kinematics(m);
    VectorPointSource source(m.points);
    WaypointStream stream(kin, {}, source);
    StreamedWaypoint w;
    while (stream.Next(&w)) {
    }
    // The deceleration ahead is 1.25 mm of path, three points here.
    EXPECT_LE(stream.max_pending(), 12u) << length;
  }
}

TEST(WaypointStreamTest, RefusesWhatBuildProgramsRefuses) {
  PlannedMotion m = Box(5.0, 0.0, 0.5);
  const PlannedMotion kin = Kinematics(m);
  const auto field_of = [&](const std::vector<PlannedPoint>& points) {
    VectorPointSource source(points);
    try {
      SurveyPrograms(kin, {}, source);
    } catch (const InvalidArgument& e) {
      return "invalid " + e.field();
    } catch (const Infeasible& e) {
      return "infeasible " + e.field();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(field_of(m.points), "accepted");
  std::vector<PlannedPoint> bad = m.points;
  bad[4].q_master[2] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(field_of(bad), "invalid points[4]");
  bad = m.points;
  bad[7].q_slave[0] = 10.0;  // beyond the TX90XL's J1
  EXPECT_EQ(field_of(bad), "infeasible points[7]");
  bad = m.points;
  bad[3].positioner_rad = 0.1;  // no axis
  EXPECT_EQ(field_of(bad), "invalid points[3].positioner_rad");
  EXPECT_EQ(field_of({m.points.front()}), "invalid points");
  PlannedMotion slow = kin;
  slow.speed_mm_per_s = 0.0;
  VectorPointSource source(m.points);
  EXPECT_THROW(WaypointStream(slow, {}, source), InvalidArgument);
}

// Lookups of two readers, the second 12 ms behind, each releasing what it
// has passed: TimingLaw's and the programs' values bit for bit, in a window
// of the same bound at any scan length.
TEST(ProgramWindowTest, LookupsAreTheWholeProgramsInABoundedWindow) {
  std::size_t held[2] = {0, 0};
  int run = 0;
  for (const double length : {30.0, 120.0}) {
    const PlannedMotion m = Box(length, 4.0, 0.5);
    const ProgramPair programs = BuildPrograms(m);
    const TimingLaw law(programs.master);
    const std::vector<SurfaceWaypoint> track = SurfaceTrack(m);
    auto source = std::make_shared<VectorPointSource>(m.points);
    const PlannedMotion kin = Kinematics(m);
    ProgramWindow window(kin, {}, source, SurveyPrograms(kin, {}, *source));
    const int a = window.AddReader();
    const int b = window.AddReader();
    EXPECT_EQ(window.duration_s(), law.duration_s());
    const double lag = 0.012;
    for (double tau = 0.0; tau < law.duration_s() + 0.1; tau += 3.7e-4) {
      for (const auto& [reader, t] : {std::pair{a, tau}, {b, tau - lag}}) {
        const double s = window.PathAt(reader, t);
        ASSERT_EQ(s, law.PathAt(t)) << t;
        ASSERT_EQ(window.SpeedAt(reader, t), law.SpeedAt(t)) << t;
        const ProgramPosition p = window.PositionAtPath(reader, s);
        const ProgramPosition q = law.PositionAtPath(s);
        ASSERT_EQ(p.segment, q.segment);
        ASSERT_EQ(p.fraction, q.fraction);
        ASSERT_EQ(p.s_mm, q.s_mm);
        ASSERT_TRUE(window.JointsAt(ProgramArm::kMaster, p) ==
                    law.JointsAtPath(programs.master, s));
        ASSERT_TRUE(window.JointsAt(ProgramArm::kSlave, p) ==
                    law.JointsAtPath(programs.slave, s));
        ASSERT_EQ(window.UpperBoundPath(reader, s),
                  UpperBoundFrom(programs.master.s_mm, s, 0));
        int line_a = 0, line_b = 0;
        double ua = 0, va = 0, ub = 0, vb = 0;
        window.SurfaceAt(p, &line_a, &ua, &va);
        PlannedSurfacePosition(track, q, &line_b, &ub, &vb);
        ASSERT_EQ(line_a, line_b);
        ASSERT_EQ(ua, ub);
        ASSERT_EQ(va, vb);
        window.Release(reader, t - 0.001);
      }
    }
    held[run++] = window.max_held();
    EXPECT_LT(window.max_held(), m.points.size() / 2);
  }
  // Four times the points, the same window.
  EXPECT_LE(held[1], held[0] + kWindowReadWaypoints);
  EXPECT_LE(held[1], 3 * kWindowReadWaypoints);
}

TEST(ProgramWindowTest, ALookupBehindTheReleasedWaypointsThrows) {
  const PlannedMotion m = Box(60.0, 4.0, 0.5);
  auto source = std::make_shared<VectorPointSource>(m.points);
  const PlannedMotion kin = Kinematics(m);
  ProgramWindow window(kin, {}, source, SurveyPrograms(kin, {}, *source));
  const int r = window.AddReader();
  const double late = 0.8 * window.duration_s();
  window.PathAt(r, late);
  window.Release(r, late);
  EXPECT_THROW(window.PathAt(r, 0.1 * window.duration_s()), std::logic_error);
  EXPECT_THROW(window.at(3), std::logic_error);
  EXPECT_THROW(window.at(window.waypoints()), std::out_of_range);
  // The ends need no waypoint.
  EXPECT_EQ(window.PathAt(r, 0.0), 0.0);
  EXPECT_EQ(window.PathAt(r, window.duration_s()), window.last_path_mm());
}

TEST(ProgramWindowTest, TimeAtAnyWaypointIsTheTimingLaws) {
  const PlannedMotion m = Box(60.0, 4.0, 0.5);
  const TimingLaw law(BuildPrograms(m).master);
  auto source = std::make_shared<VectorPointSource>(m.points);
  const PlannedMotion kin = Kinematics(m);
  ProgramWindow window(kin, {}, source, SurveyPrograms(kin, {}, *source));
  const std::size_t n = window.waypoints();
  const std::size_t held = window.held();
  for (const std::size_t i : {std::size_t{0}, std::size_t{5}, n / 2, n - 1})
    EXPECT_EQ(window.TimeAtWaypoint(i), law.TimeAtWaypoint(static_cast<int>(i)))
        << i;
  // Looked up beside the window, not by reading it ahead.
  EXPECT_EQ(window.held(), held);
  EXPECT_LT(held, n);
  const int r = window.AddReader();
  window.Release(r, 0.5 * window.duration_s());
  EXPECT_EQ(window.TimeAtWaypoint(1), law.TimeAtWaypoint(1));
}

TEST(ProgramWindowTest, TheMasterPathRatioStreamedIsTheWholeMotions) {
  const EmulatedCellConfig tube =
      testing::MakeTubeConfig(0, 62.5, 2.5, 50.0, 0.5);
  VectorPointSource source(tube.motion.points);
  EXPECT_EQ(MasterPathPerSurfaceMm(Kinematics(tube.motion), source),
            MasterPathPerSurfaceMm(tube.motion));
  const PlannedMotion box = Box(20.0, 2.0, 0.5);
  VectorPointSource box_source(box.points);
  EXPECT_EQ(MasterPathPerSurfaceMm(Kinematics(box), box_source),
            MasterPathPerSurfaceMm(box));
}

}  // namespace
}  // namespace utcell::hw
