#include "server/jobs/scan_imaging.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "server/jobs/live_gates.h"
#include "storage/acquisition_settings.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/scan_repository.h"
#include "tests/storage/temp_dir.h"

namespace utcell::jobs {
namespace {

constexpr std::size_t kSamples = 50;
constexpr double kStartUs = 2.0;
constexpr double kRateMhz = 10.0;
constexpr int kFullScale = 2047;

const imaging::Gate kGate{.start_us = 3.0, .length_us = 2.5};

/// A raster of `lines` lines of 30 records at 0.5 mm, stored in chunks of 64
/// records in a database file (zstd), and the records' gates as the
/// acquisition keeps them (StoringSink::KeepGates), chunk by chunk; some
/// records without an A-scan, the amplitude dipping over a "defect".
class StoredScanTest : public ::testing::Test {
 protected:
  void Store(int lines, std::size_t chunk_records = 64) {
    job_id_ =
        storage::JobRepository(db_)
            .Insert({.mode = "through_transmission", .request_json = "{}"})
            .id;
    storage::AcquisitionSettings settings;
    settings.sample_rate_mhz = kRateMhz;
    settings.start_us = kStartUs;
    settings.samples_per_record = kSamples;
    settings.full_scale_counts = kFullScale;
    const std::size_t n = static_cast<std::size_t>(lines) * 30;
    storage::ScanRepository scans(db_);
    scans.Create(job_id_, storage::EncodeAcquisitionSettings(settings),
                 kSamples, static_cast<std::int64_t>(n),
                 storage::SampleCompression::kZstd);
    std::vector<hw::Record> records(n);
    std::vector<std::int16_t> samples(n * kSamples, 0);
    for (std::size_t i = 0; i < n; ++i) {
      hw::Record& r = records[i];
      const int line = static_cast<int>(i / 30);
      const int at = static_cast<int>(i % 30);
      r.index = i;
      r.line = line;
      // Jittered positions, lines alternating direction.
      r.u_mm = 0.5 * (line % 2 ? 29 - at : at) + 0.013 * std::sin(i * 1.7);
      r.v_mm = 0.5 * line + 0.011 * std::cos(i * 0.9);
      if (i % 17 == 5) r.flags = hw::kRecordMissedTrigger;
      if (i % 23 == 7) r.flags = hw::kRecordPrfLimited;
      const double defect =
          std::hypot(r.u_mm - 7.0, r.v_mm - 0.5 * lines / 2.0) < 2.0 ? 0.2
                                                                     : 1.0;
      std::int16_t* s = samples.data() + i * kSamples;
      const std::size_t peak = 12 + i % 7;  // inside the gate: 10..35
      for (std::size_t j = 0; j < kSamples; ++j) {
        const double x = static_cast<double>(j) - static_cast<double>(peak);
        s[j] = static_cast<std::int16_t>(
            std::lround(defect * (1500 + static_cast<double>(i % 11) * 13) *
                        std::exp(-0.3 * x * x) * std::cos(1.9 * x)));
      }
    }
    live_.emplace(dir_.File(""), LiveSettings());
    storage::EncodedChunk encoded;
    LiveGateChunk gated;
    for (std::size_t first = 0; first < n; first += chunk_records) {
      const std::size_t m = std::min(chunk_records, n - first);
      const auto chunk = std::span<const hw::Record>(records).subspan(first, m);
      const auto chunk_samples = std::span<const std::int16_t>(samples).subspan(
          first * kSamples, m * kSamples);
      storage::Transaction tx(db_);
      encoded.Encode(static_cast<std::int64_t>(first), chunk, chunk_samples,
                     storage::SampleCompression::kZstd);
      scans.AppendEncoded(job_id_, encoded);
      tx.Commit();
      GateChunk(LiveSettings(), chunk, chunk_samples, gated);
      chunks_.push_back(gated);
      live_->Append(static_cast<std::int64_t>(first),
                    static_cast<std::int64_t>(m), gated);
    }
    records_ = static_cast<std::int64_t>(n);
  }

  static LiveGateSettings LiveSettings() {
    return {.gate = kGate,
            .start_us = kStartUs,
            .rate_mhz = kRateMhz,
            .full_scale = kFullScale,
            .samples = kSamples};
  }

  GatedCscans Gate(const LiveGates* live,
                   const imaging::Gate& gate = kGate) const {
    StepTimer timer;
    int placed = 0;
    GatedCscans out =
        GateScan(db_, job_id_, gate, kLayout, live, &timer, [&] { ++placed; });
    EXPECT_EQ(placed, 1);
    EXPECT_TRUE(timer.json().contains("positions"));
    EXPECT_TRUE(
        timer.json().contains(out.from_live ? "gate" : "decode_and_gate"));
    return out;
  }

  static void ExpectSameBits(const imaging::Cscan& a, const imaging::Cscan& b) {
    EXPECT_EQ(a.quantity, b.quantity);
    EXPECT_EQ(std::memcmp(&a.grid.u0_mm, &b.grid.u0_mm, 8), 0);
    EXPECT_EQ(std::memcmp(&a.grid.v0_mm, &b.grid.v0_mm, 8), 0);
    EXPECT_EQ(std::memcmp(&a.grid.pitch_u_mm, &b.grid.pitch_u_mm, 8), 0);
    EXPECT_EQ(std::memcmp(&a.grid.pitch_v_mm, &b.grid.pitch_v_mm, 8), 0);
    EXPECT_EQ(a.grid.width, b.grid.width);
    EXPECT_EQ(a.grid.height, b.grid.height);
    ASSERT_EQ(a.values.size(), b.values.size());
    EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(),
                          a.values.size() * sizeof(double)),
              0);
  }

  static void ExpectSame(const GatedCscans& a, const GatedCscans& b) {
    EXPECT_EQ(a.gated, b.gated);
    EXPECT_EQ(a.skipped, b.skipped);
    ExpectSameBits(a.amplitude, b.amplitude);
    ExpectSameBits(a.tof, b.tof);
  }

  static constexpr api::LiveScanLayout kLayout{
      .pitch_u_mm = 0.5, .pitch_v_mm = 0.5, .v_period_mm = 0.0};

  storage::testing::TempDir dir_;
  mutable storage::Database db_ = storage::OpenAndMigrate(dir_.File("scan.db"));
  std::string job_id_;
  std::optional<LiveGates> live_;
  std::vector<LiveGateChunk> chunks_;
  std::int64_t records_ = 0;
};

TEST_F(StoredScanTest, TheAcquisitionsGatesGiveTheDecodedCscansBitForBit) {
  Store(12);  // 360 records, 6 chunks
  const GatedCscans decoded = Gate(nullptr);
  EXPECT_FALSE(decoded.from_live);
  const GatedCscans live = Gate(&*live_);
  EXPECT_TRUE(live.from_live);
  ExpectSame(live, decoded);
  // The scan is what it seems: 360 records, 21 + 16 − 1 without an A-scan
  // (5 mod 17 and 7 mod 23; record 260 is both), a 30 × 12 grid with a dip.
  EXPECT_EQ(decoded.skipped, 36);
  EXPECT_EQ(decoded.gated, 360 - 36);
  EXPECT_EQ(decoded.amplitude.grid.width, 30);
  EXPECT_EQ(decoded.amplitude.grid.height, 12);
  double lo = 0, hi = -100;
  for (double v : decoded.amplitude.values) {
    if (!std::isfinite(v)) continue;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  EXPECT_GT(hi - lo, 10.0);  // the defect, 14 dB down
}

TEST_F(StoredScanTest, IncompleteOrOtherGatesFallBackToTheStoredRecords) {
  Store(12);
  const GatedCscans decoded = Gate(nullptr);
  // The same chunks without the last one: the spill ends short of the scan.
  {
    LiveGates short_of_it(dir_.File(""), LiveSettings());
    for (std::size_t c = 0; c + 1 < chunks_.size(); ++c)
      short_of_it.Append(static_cast<std::int64_t>(c) * 64, 64, chunks_[c]);
    EXPECT_EQ(short_of_it.records(), 320);
    const GatedCscans got = Gate(&short_of_it);
    EXPECT_FALSE(got.from_live);
    ExpectSame(got, decoded);
  }
  // A chunk missing in the middle (a resumed scan's spill would start late).
  {
    LiveGates gap(dir_.File(""), LiveSettings());
    for (std::size_t c = 0; c < chunks_.size(); ++c)
      if (c != 2)
        gap.Append(static_cast<std::int64_t>(c) * 64,
                   static_cast<std::int64_t>(chunks_[c].gates.size()) +
                       chunks_[c].skipped,
                   chunks_[c]);
    const GatedCscans got = Gate(&gap);
    EXPECT_FALSE(got.from_live);
    ExpectSame(got, decoded);
  }
  // Rolled back at the end.
  live_->Invalidate();
  {
    const GatedCscans got = Gate(&*live_);
    EXPECT_FALSE(got.from_live);
    ExpectSame(got, decoded);
  }
  // A gate other than the acquisition's: its own results, decoded.
  const imaging::Gate other{.start_us = 3.2, .length_us = 2.0};
  LiveGates complete(dir_.File(""), LiveSettings());
  for (std::size_t c = 0; c < chunks_.size(); ++c)
    complete.Append(
        static_cast<std::int64_t>(c) * 64,
        static_cast<std::int64_t>(chunks_[c].gates.size()) + chunks_[c].skipped,
        chunks_[c]);
  EXPECT_TRUE(Gate(&complete).from_live);
  const GatedCscans with_other = Gate(&complete, other);
  EXPECT_FALSE(with_other.from_live);
  ExpectSame(with_other, Gate(nullptr, other));
}

}  // namespace
}  // namespace utcell::jobs
