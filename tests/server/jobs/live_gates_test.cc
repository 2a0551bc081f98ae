#include "server/jobs/live_gates.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <vector>

#include "tests/storage/temp_dir.h"

namespace utcell::jobs {
namespace {

LiveGateSettings Settings() {
  return {.gate = {.start_us = 1.0, .length_us = 2.0},
          .start_us = 0.5,
          .rate_mhz = 10.0,
          .full_scale = 2047,
          .samples = 40};
}

/// `n` records, every third without an A-scan, each with a peak of its own
/// height at its own sample inside the gate ([1, 3] us: samples 5..25).
struct Records {
  explicit Records(std::size_t n, std::size_t samples_per_record = 40) {
    records.resize(n);
    samples.assign(n * samples_per_record, 0);
    for (std::size_t i = 0; i < n; ++i) {
      records[i].index = i;
      records[i].u_mm = 0.1 * static_cast<double>(i) + 0.01;
      records[i].v_mm = 3.0 - 0.2 * static_cast<double>(i);
      if (i % 3 == 2) records[i].flags = hw::kRecordMissedTrigger;
      std::int16_t* s = samples.data() + i * samples_per_record;
      const std::size_t at = 8 + i % 15;
      s[at - 1] = static_cast<std::int16_t>(300 + 7 * i);
      s[at] = static_cast<std::int16_t>(-(500 + 11 * i));
      s[at + 1] = static_cast<std::int16_t>(200 + 3 * i);
    }
  }
  std::vector<hw::Record> records;
  std::vector<std::int16_t> samples;
};

bool SameBits(double a, double b) { return std::memcmp(&a, &b, 8) == 0; }

TEST(LiveGatesTest, GateChunkIsApplyGateOfEveryRecordWithAnAscan) {
  const LiveGateSettings settings = Settings();
  const Records in(9);
  LiveGateChunk chunk;
  chunk.gates.resize(3);  // cleared first
  GateChunk(settings, in.records, in.samples, chunk);
  EXPECT_TRUE(chunk.complete);
  EXPECT_EQ(chunk.skipped, 3);
  ASSERT_EQ(chunk.gates.size(), 6u);
  std::size_t k = 0;
  for (std::size_t i = 0; i < in.records.size(); ++i) {
    if (i % 3 == 2) continue;
    const imaging::GateResult g = imaging::ApplyGate(
        settings.gate,
        {std::span<const std::int16_t>(in.samples).subspan(i * 40, 40),
         settings.start_us, settings.rate_mhz, settings.full_scale},
        settings.full_scale);
    const LiveGate& got = chunk.gates[k++];
    EXPECT_TRUE(SameBits(got.u_mm, in.records[i].u_mm)) << i;
    EXPECT_TRUE(SameBits(got.v_mm, in.records[i].v_mm)) << i;
    EXPECT_TRUE(SameBits(got.amplitude_db, g.amplitude_db)) << i;
    EXPECT_TRUE(SameBits(got.tof_us, g.tof_us)) << i;
  }
  // A record whose samples are missing leaves the chunk incomplete.
  GateChunk(settings, in.records,
            std::span<const std::int16_t>(in.samples).first(4 * 40 - 1), chunk);
  EXPECT_FALSE(chunk.complete);
  EXPECT_EQ(chunk.gates.size(), 2u);  // records 0 and 1; 3 lacks a sample
}

TEST(LiveGatesTest, SameGateSettingsComparesEveryMember) {
  const LiveGateSettings a = Settings();
  EXPECT_TRUE(SameGateSettings(a, a));
  std::vector<LiveGateSettings> others(7, a);
  others[0].gate.start_us = std::nextafter(a.gate.start_us, 2.0);
  others[1].gate.length_us = 2.5;
  others[2].gate.threshold_percent_fsh = 11.0;
  others[3].start_us = 0.0;
  others[4].rate_mhz = 25.0;
  others[5].full_scale = 32767;
  others[6].samples = 41;
  for (const LiveGateSettings& b : others) EXPECT_FALSE(SameGateSettings(a, b));
}

TEST(LiveGatesTest, ReadsBackEveryChunkInOrderInBlocks) {
  const storage::testing::TempDir dir;
  const LiveGateSettings settings = Settings();
  LiveGates gates(dir.File(""), settings);
  const Records in(25);
  std::vector<LiveGate> expected;
  LiveGateChunk chunk;
  for (std::size_t first = 0; first < 25; first += 10) {
    const std::size_t n = std::min<std::size_t>(10, 25 - first);
    GateChunk(settings, std::span(in.records).subspan(first, n),
              std::span(in.samples).subspan(first * 40, n * 40), chunk);
    gates.Append(static_cast<std::int64_t>(first), static_cast<std::int64_t>(n),
                 chunk);
    expected.insert(expected.end(), chunk.gates.begin(), chunk.gates.end());
  }
  EXPECT_EQ(gates.records(), 25);
  EXPECT_EQ(gates.skipped(), 8);
  EXPECT_EQ(gates.gated(), 17);
  EXPECT_TRUE(gates.Covers(25, settings));
  EXPECT_FALSE(gates.Covers(24, settings));
  EXPECT_FALSE(gates.Covers(26, settings));
  LiveGateSettings other = settings;
  other.gate.length_us = 1.0;
  EXPECT_FALSE(gates.Covers(25, other));
  std::vector<LiveGate> read;
  std::size_t visits = 0;
  gates.ForEach(
      [&](std::span<const LiveGate> block) {
        EXPECT_LE(block.size(), 4u);
        ++visits;
        read.insert(read.end(), block.begin(), block.end());
      },
      4);
  EXPECT_EQ(visits, 5u);  // 17 gates, 4 at a time
  ASSERT_EQ(read.size(), expected.size());
  EXPECT_EQ(
      std::memcmp(read.data(), expected.data(), read.size() * sizeof(LiveGate)),
      0);
  gates.Invalidate();
  EXPECT_FALSE(gates.Covers(25, settings));
}

TEST(LiveGatesTest, AChunkOutOfOrderOrIncompleteMakesItIncompleteForGood) {
  const storage::testing::TempDir dir;
  const LiveGateSettings settings = Settings();
  const Records in(20);
  LiveGateChunk first, second;
  GateChunk(settings, std::span(in.records).first(10),
            std::span(in.samples).first(400), first);
  GateChunk(settings, std::span(in.records).subspan(10),
            std::span(in.samples).subspan(400), second);
  {
    LiveGates gates(dir.File(""), settings);
    gates.Append(0, 10, first);
    EXPECT_TRUE(gates.Covers(10, settings));
    gates.Append(11, 10, second);  // a gap
    EXPECT_FALSE(gates.Covers(10, settings));
    gates.Append(10, 10, second);  // too late
    EXPECT_FALSE(gates.Covers(20, settings));
  }
  {
    LiveGates gates(dir.File(""), settings);
    gates.Append(0, 9, first);  // the count does not match the chunk's
    EXPECT_FALSE(gates.Covers(0, settings));
    EXPECT_FALSE(gates.Covers(9, settings));
  }
  {
    LiveGates gates(dir.File(""), settings);
    LiveGateChunk incomplete = first;
    incomplete.complete = false;
    gates.Append(0, 10, incomplete);
    EXPECT_FALSE(gates.Covers(10, settings));
  }
  // A resumed scan's gates start past record 0: never complete.
  {
    LiveGates gates(dir.File(""), settings);
    gates.Append(10, 10, second);
    EXPECT_FALSE(gates.Covers(10, settings));
    EXPECT_FALSE(gates.Covers(20, settings));
  }
  EXPECT_THROW(LiveGates(dir.File("missing/dir"), settings), std::system_error);
}

}  // namespace
}  // namespace utcell::jobs
