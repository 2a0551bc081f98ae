#include "engine/cell/checks.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <random>
#include <set>
#include <span>
#include <stdexcept>
#include <vector>

#include "engine/core/errors.h"
#include "tests/engine/cell/scan_fixtures.h"

namespace utcell::cell {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
using testing::BoxWallRaster;
using testing::Frames;
using testing::PlateRaster;
using testing::RawPoint;
using testing::ThreadPerTask;
using testing::TubeRaster;

PairingOptions Paper() {
  PairingOptions o;
  o.master_water_path_mm = 64;
  o.slave_water_path_mm = 64;
  return o;
}

// Largest joint change between neighbours on a line and across line steps.
struct Steps {
  double on_line = 0, across = 0;
};
Steps JointSteps(const DualTrajectory& tr) {
  Steps s;
  for (std::size_t i = 1; i < tr.points.size(); ++i) {
    const auto& a = tr.points[i - 1];
    const auto& b = tr.points[i];
    const double d = std::max((b.master.q - a.master.q).cwiseAbs().maxCoeff(),
                              (b.slave.q - a.slave.q).cwiseAbs().maxCoeff());
    (a.point.line == b.point.line ? s.on_line : s.across) =
        std::max(a.point.line == b.point.line ? s.on_line : s.across, d);
  }
  return s;
}

// Seed 000 §4.1 (Fig. 8–9): 100 × 200 mm on a side wall, 10 mm step, 0.75 mm
// sampling; smooth joint curves, no collision.
TEST(CheckTrajectory, Section41BoxRasterIsSmoothAndFeasible) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const auto raw = BoxWallRaster(box, "y-", 210, 310, 100, 300, 10, 0.75);
  // 21 lines of 134 points; the paper reports "about 1360" collected points.
  ASSERT_EQ(raw.size(), 21u * 134u);
  const DualTrajectory tr = PairAndSolve(cell, Frames(raw, 12, true), Paper());
  const FeasibilityReport r = CheckTrajectory(cell, tr);
  EXPECT_TRUE(r.feasible()) << r.violations[0].message;
  const Steps s = JointSteps(tr);
  EXPECT_LT(s.on_line, 0.2 * kDeg);  // per 0.75 mm
  EXPECT_LT(s.across, 2.0 * kDeg);   // per 10 mm line step
  EXPECT_LT(r.master.max_speed_ratio, 0.1);
}

// Seed 000 §4.2 (Fig. 10–11): the tube, 15 mm step, 2 mm sampling, all round.
TEST(CheckTrajectory, Section42TubeRasterIsSmoothAndFeasible) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube);
  const auto raw = TubeRaster(tube, 1200, 1450, 0, kPi * 250 - 15, 15, 2);
  ASSERT_EQ(raw.size(), 52u * 126u);
  const DualTrajectory tr = PairAndSolve(cell, Frames(raw, 25, true), Paper());
  const FeasibilityReport r = CheckTrajectory(cell, tr);
  EXPECT_TRUE(r.feasible()) << r.violations[0].message;
  const Steps s = JointSteps(tr);
  EXPECT_LT(s.on_line, 0.5 * kDeg);  // per 2 mm
  EXPECT_LT(s.across, 1.0 * kDeg);   // the positioner takes the 15 mm step
  EXPECT_LT(r.max_positioner_speed_ratio, 1.0);
  EXPECT_GE(r.min_clearance_mm, 25);
}

std::set<std::size_t> LineStarts(const std::vector<RawPoint>& raw) {
  std::set<std::size_t> s;
  for (std::size_t i = 1; i < raw.size(); ++i) {
    if (raw[i].line != raw[i - 1].line) s.insert(i);
  }
  return s;
}

// Without the X-axis constraint X flips on every return line: the tool turns
// about its axis at every reversal (for the slave's probe on the flange, J6
// swings by ~180°; the master's extension arm would have to swing round the
// probe axis). With the constraint, nothing of the kind. Plate, both faces
// free, so only the turning shows.
TEST(CheckTrajectory, WithoutXAxisConstraintTheWristSwingsAtEveryReversal) {
  const PartDimensions plate = PlateDimensions(300, 200, 10);
  const CellModel cell = DualStaubliPreset(plate);
  const auto raw = PlateRaster(plate, false, 20, 2);
  const std::set<std::size_t> starts = LineStarts(raw);
  ASSERT_EQ(starts.size(), 10u);

  const DualTrajectory off =
      PairAndSolve(cell, Frames(raw, 10, false), Paper());
  const FeasibilityReport r = CheckTrajectory(cell, off);
  EXPECT_FALSE(r.feasible());
  const Violation* v = r.Find("orientation_jump", "slave");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->count, starts.size());
  EXPECT_EQ(v->first_index, *starts.begin());
  EXPECT_NEAR(v->worst_value, kPi, 10 * kDeg);
  EXPECT_EQ(v->unit, "rad");
  EXPECT_NE(v->message.find("J6"), std::string::npos) << v->message;
  for (std::size_t i = 1; i < off.points.size(); ++i) {
    const kinematics::Joints dq =
        (off.points[i].slave.q - off.points[i - 1].slave.q).cwiseAbs();
    int j = 0;
    const double step = dq.maxCoeff(&j);
    if (starts.count(i) != 0) {
      EXPECT_GT(step, 150 * kDeg) << i;
      EXPECT_TRUE(j == 3 || j == 5) << "joint " << j + 1;
    } else {
      EXPECT_LT(step, 5 * kDeg) << i;
    }
  }
  // The master fails from the first reversal on, not before.
  std::size_t first_master = raw.size();
  for (const Violation& m : r.violations) {
    if (m.robot == "master")
      first_master = std::min(first_master, m.first_index);
  }
  EXPECT_EQ(first_master, *starts.begin());

  const DualTrajectory on = PairAndSolve(cell, Frames(raw, 10, true), Paper());
  const FeasibilityReport r_on = CheckTrajectory(cell, on);
  EXPECT_EQ(r_on.Find("orientation_jump"), nullptr);
  EXPECT_TRUE(r_on.feasible());
  EXPECT_LT(r_on.master.max_joint_step_rad, 2 * kDeg);
  EXPECT_LT(r_on.slave.max_joint_step_rad, 2 * kDeg);
}

// In the box, a flipping X turns the extension arm about the probe axis: the
// plan fails at the first return line.
TEST(CheckTrajectory, WithoutXAxisConstraintTheBoxPlanFails) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const auto raw = BoxWallRaster(box, "x-", 150, 350, 150, 250, 10, 2);
  const std::size_t first_return = *LineStarts(raw).begin();
  const FeasibilityReport off = CheckTrajectory(
      cell, PairAndSolve(cell, Frames(raw, 12, false), Paper()));
  EXPECT_FALSE(off.feasible());
  std::size_t first = raw.size();
  for (const Violation& v : off.violations) {
    if (v.robot == "master") first = std::min(first, v.first_index);
  }
  EXPECT_EQ(first, first_return);
  const FeasibilityReport on =
      CheckTrajectory(cell, PairAndSolve(cell, Frames(raw, 12, true), Paper()));
  EXPECT_TRUE(on.feasible());
}

TEST(CheckTrajectory, ReachNamesTheRobotAndTheFirstPoint) {
  const PartDimensions box = PaperBoxDimensions();
  CellLayout far = DualStaubliLayout();
  far.slave_x_mm = -4000;
  const CellModel cell = DualStaubliPreset(box, MasterTool::kExtensionArm, far);
  const auto pts =
      Frames(BoxWallRaster(box, "x-", 200, 300, 150, 250, 50, 25), 12, true);
  const FeasibilityReport r =
      CheckTrajectory(cell, PairAndSolve(cell, pts, Paper()));
  const Violation* v = r.Find("reach", "slave");
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->first_index, 0u);
  EXPECT_EQ(v->count, pts.size());
  // The wrist centre is ~2.7 m from the slave's shoulder: ~1.4 m too far.
  EXPECT_GT(v->worst_value, 1000);
  EXPECT_LT(v->worst_value, 2000);
  EXPECT_EQ(r.Find("reach", "master"), nullptr);
}

TEST(CheckTrajectory, JointSpeedAtTheCommandedScanSpeed) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const DualTrajectory tr = PairAndSolve(
      cell,
      Frames(BoxWallRaster(box, "x-", 200, 300, 150, 250, 10, 2), 12, true),
      Paper());
  CheckOptions slow;
  slow.speed_mm_per_s = 50;
  const FeasibilityReport ok = CheckTrajectory(cell, tr, slow);
  EXPECT_EQ(ok.Find("joint_speed"), nullptr);
  CheckOptions fast = slow;
  fast.speed_mm_per_s = 50 * 2 / ok.master.max_speed_ratio;
  const FeasibilityReport r = CheckTrajectory(cell, tr, fast);
  const Violation* v = r.Find("joint_speed", "master");
  ASSERT_NE(v, nullptr);
  // The ratio scales with the speed.
  EXPECT_NEAR(v->worst_value, 2.0, 1e-9);
  EXPECT_EQ(v->unit, "ratio");
}

// Hand-made one-point trajectories for the joint-space checks.
DualTrajectory OnePoint(const kinematics::Joints& qm,
                        const kinematics::Joints& qs) {
  DualTrajectory tr;
  tr.points.resize(1);
  tr.points[0].master.q = qm;
  tr.points[0].slave.q = qs;
  tr.points[0].master.solved = tr.points[0].slave.solved = true;
  tr.points[0].master.reachable = tr.points[0].slave.reachable = true;
  return tr;
}

TEST(CheckTrajectory, SingularitiesAndLimitMargins) {
  const CellModel cell = DualStaubliPreset(PaperBoxDimensions());
  kinematics::Joints qm, qs;
  qm << 0, 0.3, 1.0, 0, 0.01, 0;            // wrist almost singular
  qs << 179.5 * kDeg, 0.2, 1.2, 0, 0.8, 0;  // J1 within 0.5° of +180°
  CheckOptions o;
  o.check_collisions = false;
  const FeasibilityReport r = CheckTrajectory(cell, OnePoint(qm, qs), o);
  const Violation* w = r.Find("singularity_wrist", "master");
  ASSERT_NE(w, nullptr);
  EXPECT_NEAR(w->worst_value, 0.01, 1e-12);
  EXPECT_NEAR(w->limit, 5 * kDeg, 1e-12);
  const Violation* l = r.Find("joint_limits", "slave");
  ASSERT_NE(l, nullptr);
  EXPECT_NEAR(l->worst_value, 0.5 * kDeg, 1e-9);
  EXPECT_NE(l->message.find("J1"), std::string::npos);
  qm << 0, 0.3, 0.02, 0, 0.8, 0;  // stretched elbow
  const FeasibilityReport e = CheckTrajectory(cell, OnePoint(qm, qm), o);
  ASSERT_NE(e.Find("singularity_elbow", "master"), nullptr);
  EXPECT_NEAR(e.Find("singularity_elbow", "master")->worst_value, 0.02, 1e-12);
}

TEST(CheckTrajectory, ArmsCollideWithEachOther) {
  CellModel cell = DualStaubliPreset(PaperBoxDimensions());
  // Slave base 300 mm from the master's: the base columns overlap by 100 mm.
  cell.X_CS = cell.X_CM * Eigen::Translation3d(300, 0, 0);
  const FeasibilityReport r = CheckTrajectory(
      cell, OnePoint(kinematics::Joints::Zero(), kinematics::Joints::Zero()));
  const Violation* v = r.Find("collision_robots", "both");
  ASSERT_NE(v, nullptr);
  EXPECT_LE(v->worst_value, -100 + 1e-9);
  EXPECT_LT(r.min_clearance_mm, -100 + 1e-9);
  EXPECT_FALSE(r.min_clearance_pair.empty());
}

void ExpectSameReport(const FeasibilityReport& a, const FeasibilityReport& b) {
  ASSERT_EQ(a.violations.size(), b.violations.size());
  for (std::size_t k = 0; k < a.violations.size(); ++k) {
    const Violation& x = a.violations[k];
    const Violation& y = b.violations[k];
    EXPECT_EQ(x.check, y.check);
    EXPECT_EQ(x.robot, y.robot);
    EXPECT_EQ(x.first_index, y.first_index);
    EXPECT_EQ(x.count, y.count);
    EXPECT_EQ(x.worst_value, y.worst_value);
    EXPECT_EQ(x.unit, y.unit);
    EXPECT_EQ(x.limit, y.limit);
    EXPECT_EQ(x.message, y.message);
  }
  EXPECT_EQ(a.points, b.points);
  EXPECT_EQ(a.min_clearance_mm, b.min_clearance_mm);
  EXPECT_EQ(a.min_clearance_index, b.min_clearance_index);
  EXPECT_EQ(a.min_clearance_pair, b.min_clearance_pair);
  EXPECT_EQ(a.max_positioner_speed_ratio, b.max_positioner_speed_ratio);
  for (const auto& [x, y] :
       {std::pair{&a.master, &b.master}, std::pair{&a.slave, &b.slave}}) {
    EXPECT_EQ(x->unsolved, y->unsolved);
    EXPECT_EQ(x->min_limit_margin_rad, y->min_limit_margin_rad);
    EXPECT_EQ(x->min_wrist_rad, y->min_wrist_rad);
    EXPECT_EQ(x->min_elbow_rad, y->min_elbow_rad);
    EXPECT_EQ(x->min_shoulder_mm, y->min_shoulder_mm);
    EXPECT_EQ(x->min_part_clearance_mm, y->min_part_clearance_mm);
    EXPECT_EQ(x->max_speed_ratio, y->max_speed_ratio);
    EXPECT_EQ(x->max_joint_step_rad, y->max_joint_step_rad);
    EXPECT_EQ(x->max_step_joint, y->max_step_joint);
    EXPECT_EQ(x->max_step_index, y->max_step_index);
  }
}

// The trajectory with both arms' joints jolted by up to ±0.4 rad at random
// points (every 1 to 40), so that the capsules jump between neighbours.
DualTrajectory Jolted(DualTrajectory tr, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> jolt(-0.4, 0.4);
  for (std::size_t i = 0; i < tr.points.size(); i += 1 + rng() % 40) {
    for (int j = 0; j < 6; ++j) {
      tr.points[i].master.q[j] += jolt(rng);
      tr.points[i].slave.q[j] += jolt(rng);
    }
  }
  return tr;
}

// Runs the tasks in reverse order on one thread: what a caller's runner may
// do too.
Parallelism Reversed(std::size_t width) {
  return {width, [](std::size_t n, const std::function<void(std::size_t)>& f) {
            for (std::size_t k = n; k-- > 0;) f(k);
          }};
}

// The collision checks of a block of points may run in parallel: the report
// and the per-point clearances are the same for any runner and width. The
// tube's 6552 points span two blocks; a 100 mm clearance bound makes the
// probes (64 mm water paths) violate it along the whole path, and a slave
// base moved next to the master's adds robot-robot collisions.
TEST(CheckTrajectory, TheReportDoesNotDependOnTheParallelism) {
  const PartDimensions tube = PaperTubeDimensions();
  CellModel cell = DualStaubliPreset(tube);
  const auto raw = TubeRaster(tube, 1200, 1450, 0, kPi * 250 - 15, 15, 2);
  const DualTrajectory tr = PairAndSolve(cell, Frames(raw, 25, true), Paper());
  ASSERT_GT(tr.points.size(), 4096u);
  // Joints as PairAndSolve gave them before it solved in place (421eb9a).
  EXPECT_NEAR(tr.points[1000].master.q[0], -0.51628235554037671, 1e-12);
  EXPECT_NEAR(tr.points[3000].slave.q[4], 0.99913012196647355, 1e-12);
  for (const bool crowded : {false, true}) {
    CellModel c = cell;
    if (crowded) c.X_CS = c.X_CM * Eigen::Translation3d(900, 0, 0);
    CheckOptions o;
    o.min_clearance_mm = 100;
    std::vector<double> serial_clearance;
    const FeasibilityReport serial =
        CheckTrajectory(c, tr, o, &serial_clearance);
    ASSERT_NE(serial.Find("collision_part"), nullptr);
    // What the checks gave before they were split into blocks (421eb9a).
    if (crowded) {
      ASSERT_NE(serial.Find("collision_robots", "both"), nullptr);
      EXPECT_NEAR(serial.Find("collision_robots", "both")->worst_value,
                  -95.306076014035625, 1e-9);
      EXPECT_NEAR(serial.min_clearance_mm, -145.0, 1e-9);
      EXPECT_EQ(serial.min_clearance_index, 126u);
      EXPECT_EQ(serial.min_clearance_pair, "slave.base/part");
    } else {
      EXPECT_NEAR(serial.min_clearance_mm, 36.0, 1e-9);
      EXPECT_EQ(serial.min_clearance_index, 2385u);
      EXPECT_EQ(serial.min_clearance_pair, "master.extension_arm[0]/part");
    }
    for (const Parallelism& p : {Reversed(2), Reversed(5), ThreadPerTask(2),
                                 ThreadPerTask(3), ThreadPerTask(7)}) {
      SCOPED_TRACE(p.width);
      o.parallel = p;
      std::vector<double> clearance;
      ExpectSameReport(serial, CheckTrajectory(c, tr, o, &clearance));
      EXPECT_TRUE(clearance == serial_clearance);
      // Without the per-point clearances the part clearances are carried
      // from point to point as bounds: the same report.
      ExpectSameReport(serial, CheckTrajectory(c, tr, o));
    }
    o.parallel = {};
    ExpectSameReport(serial, CheckTrajectory(c, tr, o));
  }
  CheckOptions bad;
  bad.parallel.width = 0;
  try {
    CheckTrajectory(cell, tr, bad);
    FAIL() << "a width of 0 was taken";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "parallel.width");
  }
}

// Carrying a part clearance bound from point to point (when the per-point
// clearances are not asked for) skips exact clearances that cannot matter:
// the report is the one the exact clearance at every point gives. On the box
// wall with the limit above the probes' 64 mm water paths (violations along
// the whole path) and below it, with the slave crowding the master, and with
// the joints jolted at random points so that the capsules jump between
// neighbours.
TEST(CheckTrajectory, CarriedClearanceBoundsChangeNothingInTheReport) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const DualTrajectory smooth = PairAndSolve(
      cell,
      Frames(BoxWallRaster(box, "y-", 210, 310, 100, 300, 10, 0.75), 12, true),
      Paper());
  const DualTrajectory jolted = Jolted(smooth, 20261220);
  int with_part_violations = 0;
  for (const DualTrajectory* tr :
       {&smooth, static_cast<const DualTrajectory*>(&jolted)}) {
    for (const bool crowded : {false, true}) {
      for (const double limit : {25.0, 70.0, 200.0}) {
        SCOPED_TRACE(::testing::Message()
                     << (tr == &smooth ? "smooth" : "jolted") << " crowded "
                     << crowded << " limit " << limit);
        CellModel c = cell;
        if (crowded) c.X_CS = c.X_CM * Eigen::Translation3d(900, 0, 0);
        CheckOptions o;
        o.min_clearance_mm = limit;
        std::vector<double> clearance;
        const FeasibilityReport exact = CheckTrajectory(c, *tr, o, &clearance);
        with_part_violations += exact.Find("collision_part") != nullptr;
        ExpectSameReport(exact, CheckTrajectory(c, *tr, o));
        o.parallel = ThreadPerTask(3);
        ExpectSameReport(exact, CheckTrajectory(c, *tr, o));
      }
    }
  }
  // The limits above the water paths do make part violations.
  EXPECT_GE(with_part_violations, 4);
}

// The same on the tube, where the extension arm's bar sits in the bore and
// the part clearances are skipped where the tube's bound (radial for a
// segment in the bore or outside the tube) reaches what still matters: the
// report is the exact one, with the limit below the bar's clearance, near
// it (the skips then decide at the threshold) and above it, smooth and
// jolted, on one thread and on three.
TEST(CheckTrajectory, PartBoundsChangeNothingInTheTubesReport) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel cell = DualStaubliPreset(tube, MasterTool::kExtensionArm);
  const DualTrajectory smooth = PairAndSolve(
      cell,
      Frames(TubeRaster(tube, 1200, 1450, 0, kPi * 250 - 15, 15, 1.5), 25,
             true),
      Paper());
  const DualTrajectory jolted = Jolted(smooth, 20261224);
  std::vector<double> clearance;
  const FeasibilityReport base = CheckTrajectory(cell, smooth, {}, &clearance);
  const double bar = base.master.min_part_clearance_mm;
  for (const DualTrajectory* tr :
       {&smooth, static_cast<const DualTrajectory*>(&jolted)}) {
    for (const double limit :
         {25.0, bar - 0.5, bar, bar + 0.01, bar + 3.0, 80.0}) {
      SCOPED_TRACE(::testing::Message() << (tr == &smooth ? "smooth" : "jolted")
                                        << " limit " << limit);
      CheckOptions o;
      o.min_clearance_mm = limit;
      const FeasibilityReport exact = CheckTrajectory(cell, *tr, o, &clearance);
      ExpectSameReport(exact, CheckTrajectory(cell, *tr, o));
      o.parallel = ThreadPerTask(3);
      ExpectSameReport(exact, CheckTrajectory(cell, *tr, o));
    }
  }
}

// Checked a block at a time (the scan planner's way), the report and the
// per-point clearances are CheckTrajectory's whatever the blocks: on the
// tube all round with a 100 mm clearance bound (part violations along the
// path; with the slave crowding the master, robot collisions too) and on the
// box wall with joints jolted at random points (steps and speeds that
// violate, across block boundaries as within blocks).
TEST(TrajectoryChecker, BlocksOfAnySizeGiveCheckTrajectorysReport) {
  const PartDimensions tube = PaperTubeDimensions();
  const CellModel tube_cell = DualStaubliPreset(tube);
  const DualTrajectory round = PairAndSolve(
      tube_cell,
      Frames(TubeRaster(tube, 1200, 1450, 0, kPi * 250 - 15, 15, 2), 25, true),
      Paper());
  const PartDimensions box = PaperBoxDimensions();
  const CellModel box_cell = DualStaubliPreset(box);
  const DualTrajectory jolted =
      Jolted(PairAndSolve(
                 box_cell,
                 Frames(BoxWallRaster(box, "y-", 210, 310, 100, 300, 10, 0.75),
                        12, true),
                 Paper()),
             20261222);
  struct Case {
    const char* name;
    CellModel cell;
    const DualTrajectory* trajectory;
    double limit_mm;
  };
  CellModel crowded = tube_cell;
  crowded.X_CS = crowded.X_CM * Eigen::Translation3d(900, 0, 0);
  const Case cases[] = {{"tube", tube_cell, &round, 100},
                        {"tube crowded", crowded, &round, 100},
                        {"box jolted", box_cell, &jolted, 25}};
  for (const Case& c : cases) {
    const DualTrajectory& tr = *c.trajectory;
    const std::size_t n = tr.points.size();
    CheckOptions o;
    o.min_clearance_mm = c.limit_mm;
    o.parallel = ThreadPerTask(2);
    std::vector<double> whole_clearance;
    const FeasibilityReport whole =
        CheckTrajectory(c.cell, tr, o, &whole_clearance);
    ASSERT_FALSE(whole.feasible()) << c.name;
    for (const std::size_t block : {std::size_t{1}, std::size_t{7},
                                    std::size_t{1000}, std::size_t{4096}, n}) {
      SCOPED_TRACE(::testing::Message() << c.name << ", blocks of " << block);
      if (block == 1 && n > 3000) continue;  // the box covers blocks of 1
      const std::span<const PairedPoint> points(tr.points);
      TrajectoryChecker bounded(c.cell, tr, o), exact(c.cell, tr, o);
      std::vector<double> clearance(n);
      for (std::size_t first = 0; first < n; first += block) {
        const std::size_t m = std::min(block, n - first);
        bounded.Check(points.subspan(first, m));
        exact.Check(points.subspan(first, m),
                    std::span(clearance).subspan(first, m));
      }
      ExpectSameReport(whole, bounded.Finish());
      ExpectSameReport(whole, exact.Finish());
      EXPECT_TRUE(clearance == whole_clearance);
    }
  }
  TrajectoryChecker checker(box_cell, jolted, {});
  std::vector<double> short_span(2);
  EXPECT_THROW(checker.Check(std::span(jolted.points).first(3), short_span),
               std::invalid_argument);
  CheckOptions slow;
  slow.speed_mm_per_s = -1;
  EXPECT_THROW(TrajectoryChecker(box_cell, jolted, slow), InvalidArgument);
}

TEST(CheckTrajectory, RejectsANonPositiveSpeed) {
  const CellModel cell = DualStaubliPreset(PaperBoxDimensions());
  CheckOptions o;
  o.speed_mm_per_s = 0;
  EXPECT_THROW(
      CheckTrajectory(
          cell,
          OnePoint(kinematics::Joints::Zero(), kinematics::Joints::Zero()), o),
      InvalidArgument);
}

TEST(CheckTrajectory, ClearancePerPointAndMinimumAgree) {
  const PartDimensions box = PaperBoxDimensions();
  const CellModel cell = DualStaubliPreset(box);
  const DualTrajectory tr = PairAndSolve(
      cell,
      Frames(BoxWallRaster(box, "y+", 200, 300, 150, 250, 20, 5), 12, true),
      Paper());
  std::vector<double> per_point;
  const FeasibilityReport r = CheckTrajectory(cell, tr, {}, &per_point);
  ASSERT_EQ(per_point.size(), tr.points.size());
  EXPECT_DOUBLE_EQ(*std::min_element(per_point.begin(), per_point.end()),
                   r.min_clearance_mm);
  // The probes sit at their water paths: nothing comes closer than 64 mm.
  EXPECT_NEAR(r.min_clearance_mm, 64, 1e-6);
}

}  // namespace
}  // namespace utcell::cell
