#include "hw/emulation.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "engine/geometry/errors.h"
#include "tests/hw/test_cell.h"

namespace utcell::hw {
namespace {

using testing::MakeConfig;
using testing::ScanSpec;
using testing::VectorSink;

struct Lag {
  double offset_mm = 0.0;  // mean lateral offset slave vs master (cruise)
  double peak = 0.0;       // mean A-scan peak (counts, cruise)
};

// A single 40 mm line; statistics over the records in the cruise region.
Lag MeasureLag(double speed_mm_per_s, double offset_ms) {
  ScanSpec spec;
  spec.length_u_mm = 40.0;
  spec.length_v_mm = 0.0;
  spec.speed_mm_per_s = speed_mm_per_s;
  EmulationOptions e;
  e.sync_offset_ms = offset_ms;
  e.seed = 3;
  EmulatedCell cell(MakeConfig(spec, e));
  FastClock clock;
  VectorSink sink;
  const AcquisitionResult r = cell.Run(clock, sink);
  EXPECT_TRUE(r.completed) << r.error;
  Lag lag;
  int n = 0;
  const std::size_t per = static_cast<std::size_t>(r.samples_per_record);
  for (std::size_t i = 0; i < sink.records.size(); ++i) {
    const Record& rec = sink.records[i];
    if (rec.u_mm < 10.0 || rec.u_mm > 30.0) continue;
    lag.offset_mm +=
        (rec.X_W_TS.translation() - rec.X_W_TM.translation()).head<2>().norm();
    int peak = 0;
    for (std::size_t j = 0; j < per; ++j)
      peak =
          std::max(peak, std::abs(static_cast<int>(sink.samples[i * per + j])));
    lag.peak += peak;
    ++n;
  }
  lag.offset_mm /= n;
  lag.peak /= n;
  return lag;
}

TEST(EmulationTest, SyncOffsetShowsAsMisalignmentAndAmplitudeLoss) {
  const Lag none = MeasureLag(50.0, 0.0);
  const Lag lag4 = MeasureLag(50.0, 4.0);
  const Lag lag8 = MeasureLag(50.0, 8.0);
  const Lag fast8 = MeasureLag(100.0, 8.0);
  const Lag big = MeasureLag(100.0, 30.0);
  // Zero offset: the probes stay coaxial.
  EXPECT_LT(none.offset_mm, 1e-3);
  // The slave lags by speed × offset along the scan direction.
  EXPECT_NEAR(lag4.offset_mm, 50.0 * 0.004, 0.01);
  EXPECT_NEAR(lag8.offset_mm, 50.0 * 0.008, 0.01);
  EXPECT_NEAR(fast8.offset_mm, 100.0 * 0.008, 0.01);
  EXPECT_NEAR(big.offset_mm, 100.0 * 0.030, 0.02);
  // Amplitude falls with the misalignment.
  EXPECT_GT(none.peak, 100.0);
  EXPECT_LT(fast8.peak, none.peak);
  EXPECT_LT(big.peak, fast8.peak);
  EXPECT_LT(big.peak, 0.9 * none.peak);
}

TEST(EmulationTest, SyncJitterScattersTheLag) {
  ScanSpec spec;
  spec.length_u_mm = 30.0;
  spec.length_v_mm = 0.0;
  EmulationOptions e;
  e.sync_offset_ms = 2.0;
  e.sync_jitter_ms = 1.0;
  e.seed = 5;
  EmulatedCell cell(MakeConfig(spec, e));
  FastClock clock;
  VectorSink sink;
  ASSERT_TRUE(cell.Run(clock, sink).completed);
  double lo = 1e9, hi = 0.0;
  for (const Record& r : sink.records) {
    if (r.u_mm < 8.0 || r.u_mm > 22.0) continue;
    const double d =
        (r.X_W_TS.translation() - r.X_W_TM.translation()).head<2>().norm();
    lo = std::min(lo, d);
    hi = std::max(hi, d);
  }
  // The slave is always behind by at least the offset, sometimes more.
  EXPECT_GE(lo, 50.0 * 0.002 - 1e-3);
  EXPECT_GT(hi, 50.0 * 0.0025);
}

TEST(EmulationTest, ValidatesOptions) {
  EmulationOptions o;
  EXPECT_NO_THROW(ValidateEmulationOptions(o));
  o.sync_offset_ms = -1;
  EXPECT_THROW(ValidateEmulationOptions(o), InvalidArgument);
  o = {};
  o.missed_trigger_rate = 1.5;
  try {
    ValidateEmulationOptions(o);
    ADD_FAILURE();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "missed_trigger_rate");
  }
  o = {};
  o.noise_db = 3.0;
  EXPECT_THROW(ValidateEmulationOptions(o), InvalidArgument);
  o = {};
  o.controller_stop_at_point = 100000;
  EXPECT_THROW(EmulatedCell(MakeConfig(ScanSpec{}, o)), InvalidArgument);
}

TEST(EmulationTest, GainDriftAndSaturation) {
  ScanSpec spec;
  spec.length_u_mm = 20.0;
  spec.length_v_mm = 0.0;
  EmulationOptions e;
  e.gain_drift_db = 6.0;
  EmulatedCell cell(MakeConfig(spec, e));
  FastClock clock;
  VectorSink sink;
  ASSERT_TRUE(cell.Run(clock, sink).completed);
  const Record& first = sink.records.front();
  const Record& last = sink.records.back();
  // +6 dB over the scan: the last record is about twice the first.
  EXPECT_NEAR(
      static_cast<double>(last.max_count) / first.max_count,
      std::pow(10.0, 6.0 * last.time_s / cell.planned_duration_s() / 20.0),
      0.05);

  EmulatedCellConfig loud = MakeConfig(spec);
  loud.pulser.gain_db = 40.0;
  EmulatedCell cell2(loud);
  VectorSink sink2;
  const AcquisitionResult r = cell2.Run(clock, sink2);
  EXPECT_EQ(r.saturated, sink2.records.size());
  EXPECT_TRUE(sink2.records[5].flags & kRecordSaturated);
  EXPECT_GT(sink2.records[5].saturated_samples, 0);
}

TEST(EmulationTest, ExpectedRecordsAndClock) {
  ScanSpec spec;
  spec.length_u_mm = 5.0;
  spec.length_v_mm = 1.0;
  EmulatedCell cell(MakeConfig(spec));
  EXPECT_EQ(cell.expected_records(), 3u * 11u);
  EXPECT_GT(cell.planned_duration_s(), 15.0 / 50.0);
  EXPECT_NE(dynamic_cast<FastClock*>(MakeClock(ClockKind::kFast).get()),
            nullptr);
  EXPECT_NE(dynamic_cast<RealtimeClock*>(MakeClock(ClockKind::kRealtime).get()),
            nullptr);
}

// The cell's controllers run its programs in place: no copy per controller
// (they are the largest per-point arrays of an acquisition), and the same
// records as controllers loaded with copies.
TEST(EmulationTest, ControllersRunTheCellsProgramsInPlace) {
  ScanSpec spec;
  spec.length_u_mm = 5.0;
  spec.length_v_mm = 1.0;
  EmulationOptions e;
  e.sync_jitter_ms = 1.0;
  e.seed = 7;
  EmulatedCell cell(MakeConfig(spec, e));
  FastClock clock;
  VectorSink in_place;
  ASSERT_TRUE(cell.Run(clock, in_place).completed);
  EXPECT_EQ(&cell.master().program(), &cell.programs().master);
  EXPECT_EQ(&cell.slave().program(), &cell.programs().slave);
  // One timing law for both, and no planned points kept beside the programs:
  // the track holds their (u, v, line).
  EXPECT_TRUE(cell.master().timing().SharesProfileWith(cell.slave().timing()));
  EXPECT_TRUE(cell.config().motion.points.empty());
  EXPECT_EQ(cell.track().size(), cell.programs().master.q.size());
  EmulatedCell other(MakeConfig(spec, e));
  FastClock clock2;
  VectorSink copied;
  ASSERT_TRUE(
      RunAcquisition(other.devices(), other.job(), clock2, copied).completed);
  EXPECT_NE(&other.master().program(), &other.programs().master);
  EXPECT_FALSE(
      other.master().timing().SharesProfileWith(other.slave().timing()));
  ASSERT_EQ(in_place.records.size(), copied.records.size());
  ASSERT_EQ(in_place.records.size(), cell.expected_records());
  for (std::size_t i = 0; i < copied.records.size(); ++i) {
    EXPECT_EQ(in_place.records[i].time_s, copied.records[i].time_s);
    EXPECT_TRUE(in_place.records[i].q_master == copied.records[i].q_master);
    EXPECT_TRUE(in_place.records[i].q_slave == copied.records[i].q_slave);
  }
  EXPECT_TRUE(in_place.samples == copied.samples);
}

}  // namespace
}  // namespace utcell::hw
