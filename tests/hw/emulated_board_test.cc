#include "hw/emulated_board.h"

#include <gtest/gtest.h>

#include <cmath>

#include "engine/core/errors.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

using testing::MakeConfig;
using testing::ScanSpec;
using testing::VectorSink;

struct Run {
  std::unique_ptr<EmulatedCell> cell;
  VectorSink sink;
  AcquisitionResult result;
};

std::unique_ptr<Run> RunScan(EmulatedCellConfig config) {
  auto run = std::make_unique<Run>();
  run->cell = std::make_unique<EmulatedCell>(std::move(config));
  FastClock clock;
  run->result = run->cell->Run(clock, run->sink);
  return run;
}

TEST(EmulatedBoardTest, TriggerSpacingEqualsIncrementWithinSampling) {
  ScanSpec spec;
  spec.length_u_mm = 20.0;
  spec.length_v_mm = 1.0;
  auto run = RunScan(MakeConfig(spec));
  ASSERT_TRUE(run->result.completed) << run->result.error;
  const auto& rec = run->sink.records;
  ASSERT_EQ(rec.size(), run->cell->expected_records());
  ASSERT_EQ(rec.size(), 3u * 41u);
  // One board sample's travel at the commanded speed.
  const double resolution = spec.speed_mm_per_s / 10000.0;
  int pairs = 0;
  for (std::size_t i = 1; i < rec.size(); ++i) {
    if (rec[i].line != rec[i - 1].line) continue;
    const double d =
        (rec[i].X_WTM.translation() - rec[i - 1].X_WTM.translation()).norm();
    EXPECT_NEAR(d, spec.pitch_mm, resolution + 1e-6) << "record " << i;
    ++pairs;
  }
  EXPECT_EQ(pairs, 3 * 40);
  EXPECT_EQ(run->result.merged_increments, 0u);
}

TEST(EmulatedBoardTest, RecordsAgreeWithPlannedUv) {
  ScanSpec spec;
  spec.length_u_mm = 10.0;
  spec.length_v_mm = 1.5;
  spec.pitch_mm = 0.25;
  const EmulatedCellConfig config = MakeConfig(spec);
  const std::vector<SurfaceWaypoint> pts = SurfaceTrack(config.motion);
  auto run = RunScan(config);
  ASSERT_TRUE(run->result.completed) << run->result.error;
  const auto& rec = run->sink.records;
  ASSERT_EQ(rec.size(), pts.size());
  // The line's first trigger is up to one sample's travel past the line start
  // and every later one up to one more past its threshold.
  const double resolution = 2.0 * spec.speed_mm_per_s / 10000.0;
  for (std::size_t i = 0; i < rec.size(); ++i) {
    EXPECT_EQ(rec[i].line, pts[i].line);
    EXPECT_NEAR(rec[i].u_mm, pts[i].u_mm, resolution + 1e-6) << i;
    EXPECT_NEAR(rec[i].v_mm, pts[i].v_mm, resolution + 1e-6) << i;
    // The measured probe position is the planned one (W x = u, y = v).
    EXPECT_NEAR(rec[i].X_WTM.translation().x(), pts[i].u_mm, resolution + 1e-3);
    EXPECT_NEAR(rec[i].X_WTM.translation().y(), pts[i].v_mm, resolution + 1e-3);
    EXPECT_EQ(rec[i].index, i);
    if (i > 0) {
      EXPECT_GT(rec[i].time_s, rec[i - 1].time_s);
    }
  }
}

TEST(EmulatedBoardTest, RateAboveTheBoardIsFlagged) {
  // 2 m/s at 0.1 mm needs 20 kHz: above the board's 10 kHz and the PRF.
  const TriggerRateCheck c = CheckTriggerRate(2000.0, 0.1, 10000.0, 5000.0);
  EXPECT_DOUBLE_EQ(c.required_hz, 20000.0);
  EXPECT_TRUE(c.exceeds_board);
  EXPECT_TRUE(c.exceeds_prf);
  EXPECT_FALSE(c.ok());
  const TriggerRateCheck fine = CheckTriggerRate(50.0, 0.5, 10000.0, 5000.0);
  EXPECT_TRUE(fine.ok());
  EXPECT_THROW(CheckTriggerRate(50.0, 0.0, 1e4, 5e3), InvalidArgument);

  // The same situation in a run: a board sampling at 40 Hz for a 100 Hz
  // trigger rate merges increments and flags the records.
  ScanSpec spec;
  spec.length_u_mm = 20.0;
  spec.length_v_mm = 0.0;
  EmulatedCellConfig config = MakeConfig(spec);
  config.board.sample_rate_hz = 40.0;
  auto run = RunScan(config);
  ASSERT_TRUE(run->result.completed) << run->result.error;
  EXPECT_TRUE(run->cell->rate_check().exceeds_board);
  EXPECT_GT(run->result.merged_increments, 10u);
  std::uint64_t merged = 0;
  for (const Record& r : run->sink.records) {
    EXPECT_EQ((r.flags & kRecordMergedIncrements) != 0,
              r.merged_increments > 0);
    merged += static_cast<std::uint64_t>(r.merged_increments);
  }
  EXPECT_EQ(merged, run->result.merged_increments);
  // Every increment is accounted for: sent or merged.
  EXPECT_NEAR(static_cast<double>(run->sink.records.size() + merged), 41.0,
              1.0);
}

TEST(EmulatedBoardTest, PulserPrfLimitLosesPulses) {
  ScanSpec spec;
  spec.length_u_mm = 20.0;
  spec.length_v_mm = 0.0;
  EmulatedCellConfig config = MakeConfig(spec);
  config.pulser.prf_hz = 60.0;  // the scan needs 100 Hz
  auto run = RunScan(config);
  ASSERT_TRUE(run->result.completed);
  EXPECT_TRUE(run->cell->rate_check().exceeds_prf);
  EXPECT_GT(run->result.prf_limited, 5u);
  for (const Record& r : run->sink.records) {
    if (r.flags & kRecordPrfLimited) {
      EXPECT_FALSE(r.has_ascan());
    }
  }
}

TEST(EmulatedBoardTest, ConfigureRejectsOutOfRangeSettings) {
  EmulatedCellConfig config = MakeConfig(ScanSpec{});
  EmulatedCell cell(config);
  EXPECT_THROW(cell.board().Configure({0.05, 10000.0}), InvalidArgument);
  EXPECT_THROW(cell.board().Configure({0.5, 20000.0}), InvalidArgument);
  EXPECT_NO_THROW(cell.board().Configure({0.1, 10000.0}));
  EXPECT_THROW(EmulatedPositionBoard(&cell.master(), &cell.slave(),
                                     BoardKinematics{kinematics::Rx160()},
                                     BoardEmulation{0, 1.5}),
               InvalidArgument);
}

TEST(EmulatedBoardTest, MissedTriggersAtTheRequestedRate) {
  ScanSpec spec;
  spec.length_u_mm = 50.0;
  spec.length_v_mm = 2.0;
  EmulationOptions e;
  e.missed_trigger_rate = 0.2;
  e.seed = 7;
  auto run = RunScan(MakeConfig(spec, e));
  const double n = static_cast<double>(run->sink.records.size());
  ASSERT_EQ(run->sink.records.size(), 5u * 101u);
  const double missed = static_cast<double>(run->result.missed_triggers);
  EXPECT_NEAR(missed / n, 0.2, 0.05);
  for (const Record& r : run->sink.records) {
    if (r.flags & kRecordMissedTrigger) {
      EXPECT_EQ(r.max_count, 0);
    }
  }
}

TEST(EmulatedBoardTest, TurningPartTriggersEveryIncrementOfArc) {
  // The robots stand still; the positioner turns the part so that the master
  // probe travels 20 mm of arc on the part (radius 40 mm): the board reads
  // the axis with the joints and triggers on the path relative to the part.
  const double r = 40.0, step = 0.5 / r;
  EmulatedCellConfig config = MakeConfig(ScanSpec{});
  config.motion = testing::MakeTurningPlan(r, step, 41);
  auto run = RunScan(config);
  ASSERT_TRUE(run->result.completed) << run->result.error;
  const auto& rec = run->sink.records;
  ASSERT_EQ(rec.size(), 41u);
  EXPECT_EQ(run->cell->expected_records(), 41u);
  // 20 mm of arc; the board sums chords of 4 ms cycles (0.2 mm), shorter by
  // a relative (0.2 / 40)² / 24 = 1e-6.
  EXPECT_NEAR(run->cell->board().path_mm(), 20.0, 1e-4);
  const double resolution = 50.0 / 10000.0;
  const Eigen::Vector3d centre = config.motion.positioner->X_WA.translation();
  for (std::size_t i = 0; i < rec.size(); ++i) {
    const Eigen::Vector3d d = rec[i].X_WTM.translation() - centre;
    EXPECT_NEAR(d.head<2>().norm(), r, 1e-6) << i;
    // The probe is where the encoder angle puts it: at −θ about the axis.
    EXPECT_NEAR(std::atan2(d.y(), d.x()), -rec[i].positioner_rad, 1e-8) << i;
    EXPECT_NEAR(rec[i].positioner_rad, i * step, 2 * resolution / r) << i;
    EXPECT_NEAR(rec[i].u_mm, i * 0.5, 2 * resolution + 1e-6) << i;
    if (i > 0) {
      EXPECT_NEAR(
          (rec[i].X_WTM.translation() - rec[i - 1].X_WTM.translation()).norm(),
          0.5, resolution + 1e-6)
          << i;
    }
  }
}

}  // namespace
}  // namespace utcell::hw
