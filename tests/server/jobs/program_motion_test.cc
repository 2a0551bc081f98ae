#include "server/jobs/program_motion.h"

#include <gtest/gtest.h>

#include <span>
#include <string>
#include <vector>

#include "engine/cell/cell.h"
#include "engine/kinematics/staubli.h"
#include "server/jobs/pipeline.h"
#include "storage/migrations.h"
#include "storage/program_repository.h"
#include "tests/api/val3_zip_support.h"

namespace utcell::jobs {
namespace {

using api::testing::MakeZip;
using api::testing::WriterApplication;

// The writer's applications (tests/api/val3_zip_support.h: both on the
// RX160, 14 points, 3 lines) in a cell of two RX160s.
class ProgramMotionTest : public ::testing::Test {
 protected:
  ProgramMotionTest() {
    cell_ = cell::DualStaubliPreset({.kind = cell::PartKind::kSemiEnclosedBox,
                                     .length_mm = 520,
                                     .width_mm = 500,
                                     .height_mm = 400,
                                     .thickness_mm = 12});
    cell_.slave = kinematics::Rx160();
  }
  std::string Store(const api::testing::ZipEntries& entries) {
    const std::string zip = MakeZip(entries);
    const auto bytes = std::as_bytes(std::span(zip));
    return storage::ProgramRepository(db_)
        .Insert({.name = "p",
                 .checksum = "x",
                 .summary_json = "{}",
                 .zip = std::vector<std::byte>(bytes.begin(), bytes.end())})
        .id;
  }
  // Points 1 mrad of J1 apart (about 1.5 mm: a movel's straight line and
  // the joints' path stay within microns), or `step` apart.
  static api::testing::ZipEntries Pair(
      const std::vector<int>& slave_lines = api::testing::kWriterLines,
      double step = kStep) {
    api::testing::ZipEntries e =
        WriterApplication("master", api::testing::kWriterLines, step);
    for (auto& f : WriterApplication("slave", slave_lines, step))
      e.push_back(std::move(f));
    return e;
  }
  static constexpr double kStep = 0.001;
  // The pairing's block of points first, … as the programs' joints.
  static std::vector<cell::PairedPoint> Block(std::size_t first, std::size_t n,
                                              double step = kStep) {
    std::vector<cell::PairedPoint> block(n);
    for (std::size_t k = 0; k < n; ++k) {
      kinematics::Joints q;
      q << 0.1 + step * static_cast<double>(first + k), 0.3, 1.2, -0.5, 0.6,
          0.2;
      block[k].master.q = q;
      block[k].master.solved = true;
      block[k].slave.q = q;
      block[k].slave.solved = true;
    }
    return block;
  }
  static std::vector<bool> Triggers() {
    std::vector<bool> t;
    for (int l : api::testing::kWriterLines) t.push_back(l >= 0);
    return t;
  }
  // What StageError `f` throws ("" for none).
  template <class F>
  static std::string Error(F f) {
    try {
      f();
    } catch (const StageError& e) {
      return e.stage() + ": " + e.what();
    }
    return "";
  }

  storage::Database db_ = storage::OpenAndMigrate(":memory:");
  cell::CellModel cell_;
};

TEST_F(ProgramMotionTest, TheWritersPointsGiveThePlannedJointsToThePairing) {
  const ProgramMotion motion(db_, Store(Pair()), cell_);
  ASSERT_EQ(motion.points(), 14u);  // the movej and the movel to pScan[0]: one
  EXPECT_EQ(Error([&] { motion.CheckPlan(Triggers()); }), "");
  // A pairing that put the flanges where the programs do: the joints are
  // the programs'.
  std::vector<cell::PairedPoint> block = Block(0, 14);
  for (auto& p : block) p.master.q[5] += 2 * M_PI;  // J6 a turn on: same pose
  motion.Apply(block, 0);
  for (std::size_t i = 0; i < block.size(); ++i) {
    EXPECT_NEAR(block[i].master.q[0], 0.1 + kStep * static_cast<double>(i),
                1e-7);
    EXPECT_NEAR(block[i].master.q[5], 0.2, 1e-7);
  }
}

TEST_F(ProgramMotionTest, RefusalsNameThePoint) {
  EXPECT_NE(Error([&] { ProgramMotion(db_, "gone", cell_); }).find("gone"),
            std::string::npos);
  std::vector<int> late = api::testing::kWriterLines;
  late[7] = -1;
  const std::string disagree =
      Error([&] { ProgramMotion(db_, Store(Pair(late)), cell_); });
  EXPECT_NE(disagree.find("planning: the two programs disagree at point 8"),
            std::string::npos)
      << disagree;
  const ProgramMotion motion(db_, Store(Pair()), cell_);
  std::vector<bool> t = Triggers();
  t.pop_back();
  EXPECT_NE(Error([&] { motion.CheckPlan(t); }).find("raster 13"),
            std::string::npos);
  t = Triggers();
  t[6] = true;
  const std::string lines = Error([&] { motion.CheckPlan(t); });
  EXPECT_NE(lines.find("point 6 (master/scan.pgx:"), std::string::npos)
      << lines;
  // A pairing 1 mm away from the programs' master at point 3.
  std::vector<cell::PairedPoint> block = Block(2, 2);
  block[1].master.q[1] += 0.001;  // about 1 mm at the flange
  const std::string off = Error([&] { motion.Apply(block, 2); });
  EXPECT_NE(off.find("cell: point 3 (master/scan.pgx:"), std::string::npos)
      << off;
  EXPECT_NE(off.find("master's flange"), std::string::npos) << off;
}

// Points 50 mrad of J1 apart (some 80 mm): the controllers execute the
// movels as VAL3 does, straight lines between them, however far apart.
TEST_F(ProgramMotionTest, SparseMovelsAreExecutedAsStraightLines) {
  const ProgramMotion motion(db_, Store(Pair(api::testing::kWriterLines, 0.05)),
                             cell_);
  std::vector<cell::PairedPoint> block = Block(0, 14, 0.05);
  EXPECT_EQ(Error([&] { motion.Apply(block, 0); }), "");
  const hw::ExecutedPrograms x = motion.Execute(0.004, 1000);
  EXPECT_GT(x.waypoints.size(), 10 * motion.points());
  // The same programs on both arms: no arm waits for the other.
  EXPECT_EQ(x.holds, 0u);
  for (std::size_t i = 1; i < x.target_time_s.size(); ++i)
    EXPECT_GT(x.target_time_s[i], x.target_time_s[i - 1]) << i;
  // Setpoints on the lines: the servo's joints halfway between two are
  // within microns of them.
  EXPECT_LT(x.max_line_off_mm, 0.01);
  for (std::size_t i = 1; i < x.waypoints.size(); ++i)
    ASSERT_GT(x.waypoints[i].t_s, x.waypoints[i - 1].t_s);
}

}  // namespace
}  // namespace utcell::jobs
