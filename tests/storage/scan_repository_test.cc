#include "storage/scan_repository.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "tests/storage/fake_clock.h"
#include "tests/storage/sub_journal_counter.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using testing::FakeClock;
using testing::TempDir;

constexpr int kSamples = 50;

/// A raster of `lines` lines of `per_line` records at 0.5 mm, zigzag.
ScanRecord RasterRecord(std::int64_t index, int per_line) {
  ScanRecord r;
  const int line = static_cast<int>(index / per_line);
  const int k = static_cast<int>(index % per_line);
  const int i = line % 2 == 0 ? k : per_line - 1 - k;
  r.line = line;
  r.u_mm = 10.0 + 0.5 * i;
  r.v_mm = 20.0 + 0.5 * line;
  r.time_s = 0.01 * static_cast<double>(index);
  r.flags = static_cast<std::uint32_t>(index % 3);
  r.p_W_TM = {r.u_mm, r.v_mm, -61.0};
  r.p_W_TS = {r.u_mm, r.v_mm, 73.0};
  r.q_W_TS = {0, 1, 0, 0};
  for (int j = 0; j < 6; ++j) {
    r.joints_master_rad[j] = 0.1 * j + 1e-3 * static_cast<double>(index);
    r.joints_slave_rad[j] = -0.1 * j;
  }
  r.positioner_rad = 0.25;
  r.merged_increments = static_cast<int>(index % 2);
  r.saturated_samples = static_cast<int>(index % 5);
  r.min_count = static_cast<std::int16_t>(-100 - index % 7);
  r.max_count = static_cast<std::int16_t>(100 + index % 11);
  return r;
}

std::int16_t SampleValue(std::int64_t index, int j) {
  return static_cast<std::int16_t>(
      std::lround(500.0 * std::sin(0.3 * j + 0.01 * index)) + (j % 3) - 1);
}

void Chunk(std::int64_t first, std::int64_t n, int per_line,
           std::vector<ScanRecord>* records,
           std::vector<std::int16_t>* samples) {
  records->clear();
  samples->clear();
  for (std::int64_t i = first; i < first + n; ++i) {
    records->push_back(RasterRecord(i, per_line));
    for (int j = 0; j < kSamples; ++j) samples->push_back(SampleValue(i, j));
  }
}

class ScanRepositoryTest : public ::testing::TestWithParam<SampleCompression> {
 protected:
  ScanRepositoryTest()
      : db_(OpenAndMigrate(":memory:")),
        jobs_(db_, clock_.clock()),
        scans_(db_, clock_.clock()),
        job_(jobs_.Insert(
            {.mode = "through_transmission", .request_json = "{}"})) {}

  /// Stores `total` records of a raster with `per_line` per line in chunks.
  void Fill(std::int64_t total, int per_line, std::int64_t chunk) {
    scans_.Create(job_.id, R"({"sample_rate_mhz":50})", kSamples, total,
                  GetParam());
    std::vector<ScanRecord> records;
    std::vector<std::int16_t> samples;
    for (std::int64_t first = 0; first < total; first += chunk) {
      Chunk(first, std::min(chunk, total - first), per_line, &records,
            &samples);
      scans_.AppendChunk(job_.id, first, records, samples);
    }
  }

  FakeClock clock_;
  Database db_;
  JobRepository jobs_;
  ScanRepository scans_;
  JobRecord job_;
};

TEST(ScanRecordLayoutTest, PackUnpackRoundTripsEveryField) {
  const ScanRecord r = RasterRecord(12345, 41);
  std::vector<std::byte> bytes(kScanRecordBytes);
  PackScanRecord(r, bytes.data());
  const ScanRecord back = UnpackScanRecord(bytes.data());
  EXPECT_EQ(back.time_s, r.time_s);
  EXPECT_EQ(back.line, r.line);
  EXPECT_EQ(back.flags, r.flags);
  EXPECT_EQ(back.u_mm, r.u_mm);
  EXPECT_EQ(back.v_mm, r.v_mm);
  EXPECT_EQ(back.positioner_rad, r.positioner_rad);
  EXPECT_EQ(back.p_W_TM, r.p_W_TM);
  EXPECT_EQ(back.q_W_TM, r.q_W_TM);
  EXPECT_EQ(back.p_W_TS, r.p_W_TS);
  EXPECT_EQ(back.q_W_TS, r.q_W_TS);
  EXPECT_EQ(back.joints_master_rad, r.joints_master_rad);
  EXPECT_EQ(back.joints_slave_rad, r.joints_slave_rad);
  EXPECT_EQ(back.merged_increments, r.merged_increments);
  EXPECT_EQ(back.saturated_samples, r.saturated_samples);
  EXPECT_EQ(back.min_count, r.min_count);
  EXPECT_EQ(back.max_count, r.max_count);
}

TEST(ScanRecordLayoutTest, UAndVSitAtTheOffsetsNearestReads) {
  ScanRecord r;
  r.u_mm = 123.25;
  r.v_mm = -7.5;
  std::vector<std::byte> bytes(kScanRecordBytes);
  PackScanRecord(r, bytes.data());
  double u = 0, v = 0;
  std::memcpy(&u, bytes.data() + 16, sizeof u);
  std::memcpy(&v, bytes.data() + 24, sizeof v);
  EXPECT_EQ(u, 123.25);
  EXPECT_EQ(v, -7.5);
}

TEST_P(ScanRepositoryTest, EveryRecordReadsBackByIndex) {
  const std::int64_t total = 1000;
  Fill(total, 37, 128);
  auto info = scans_.Info(job_.id);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->records_stored, total);
  EXPECT_EQ(info->records_expected, total);
  EXPECT_EQ(info->chunks, 8);
  EXPECT_EQ(info->samples_per_record, kSamples);
  EXPECT_EQ(info->compression, GetParam());
  EXPECT_EQ(info->sample_bytes_raw, total * kSamples * 2);
  EXPECT_EQ(info->settings_json, R"({"sample_rate_mhz":50})");
  if (GetParam() == SampleCompression::kNone)
    EXPECT_EQ(info->sample_bytes_stored, info->sample_bytes_raw);
  else
    EXPECT_LT(info->sample_bytes_stored, info->sample_bytes_raw);
  for (std::int64_t i : {0L, 1L, 127L, 128L, 129L, 500L, 998L, 999L}) {
    auto a = scans_.Get(job_.id, i);
    ASSERT_TRUE(a) << i;
    EXPECT_EQ(a->index, i);
    const ScanRecord want = RasterRecord(i, 37);
    EXPECT_EQ(a->record.u_mm, want.u_mm);
    EXPECT_EQ(a->record.v_mm, want.v_mm);
    EXPECT_EQ(a->record.joints_master_rad, want.joints_master_rad);
    ASSERT_EQ(a->samples.size(), static_cast<std::size_t>(kSamples));
    for (int j = 0; j < kSamples; ++j)
      ASSERT_EQ(a->samples[j], SampleValue(i, j)) << i << " " << j;
  }
  EXPECT_FALSE(scans_.Get(job_.id, total));
  EXPECT_FALSE(scans_.Get(job_.id, -1));
  EXPECT_FALSE(scans_.Get("no-such-job", 0));
}

TEST_P(ScanRepositoryTest, ChunksMustBeContiguous) {
  scans_.Create(job_.id, "{}", kSamples, 100, GetParam());
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  Chunk(0, 10, 10, &records, &samples);
  scans_.AppendChunk(job_.id, 0, records, samples);
  // A duplicate and a gap are refused; nothing is stored by either.
  EXPECT_THROW(scans_.AppendChunk(job_.id, 0, records, samples),
               std::invalid_argument);
  Chunk(20, 10, 10, &records, &samples);
  EXPECT_THROW(scans_.AppendChunk(job_.id, 20, records, samples),
               std::invalid_argument);
  Chunk(10, 10, 10, &records, &samples);
  samples.pop_back();
  EXPECT_THROW(scans_.AppendChunk(job_.id, 10, records, samples),
               std::invalid_argument);
  EXPECT_EQ(scans_.Info(job_.id)->records_stored, 10);
  EXPECT_THROW(scans_.AppendChunk("no-such-job", 0, records, samples), Error);
  EXPECT_THROW(scans_.Create(job_.id, "{}", kSamples, 100, GetParam()), Error);
  EXPECT_THROW(scans_.Create("no-such-job", "{}", kSamples, 1, GetParam()),
               Error);
}

TEST_P(ScanRepositoryTest, AChunkEncodedElsewhereIsStoredAsAppendChunkStores) {
  // The same 300 records once through AppendChunk, once encoded on another
  // thread and stored with AppendEncoded: identical rows and counters.
  JobRecord other =
      jobs_.Insert({.mode = "through_transmission", .request_json = "{}"});
  scans_.Create(job_.id, "{}", kSamples, 300, GetParam());
  scans_.Create(other.id, "{}", kSamples, 300, GetParam());
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  EncodedChunk encoded;
  for (std::int64_t first = 0; first < 300; first += 100) {
    Chunk(first, 100, 37, &records, &samples);
    scans_.AppendChunk(job_.id, first, records, samples);
    std::thread([&] {
      encoded.Encode(first, records, samples, GetParam());
    }).join();
    EXPECT_EQ(encoded.first_record(), first);
    EXPECT_EQ(encoded.records(), 100u);
    EXPECT_EQ(encoded.raw_sample_values(), 100u * kSamples);
    scans_.AppendEncoded(other.id, encoded);
  }
  const auto a = scans_.Info(job_.id), b = scans_.Info(other.id);
  EXPECT_EQ(a->records_stored, b->records_stored);
  EXPECT_EQ(a->chunks, b->chunks);
  EXPECT_EQ(a->sample_bytes_stored, b->sample_bytes_stored);
  EXPECT_EQ(a->sample_bytes_raw, b->sample_bytes_raw);
  auto rows = db_.Prepare(
      "SELECT c.first_record, c.u_min, c.u_max, c.v_min, c.v_max, "
      "c.records, s.raw_bytes, s.data FROM scan_chunks c JOIN scan_samples s "
      "ON s.chunk_id = c.id WHERE c.job_id = :job ORDER BY c.first_record");
  const auto dump = [&](const std::string& job) {
    rows.Reset();
    rows.BindText(":job", job);
    std::vector<std::string> out;
    while (rows.Step()) {
      std::string row;
      for (int c = 0; c < 8; ++c) {
        const auto blob = rows.ColumnBlob(c);
        row.append(reinterpret_cast<const char*>(blob.data()), blob.size());
        row.push_back('|');
      }
      out.push_back(row);
    }
    return out;
  };
  const std::vector<std::string> ra = dump(job_.id), rb = dump(other.id);
  ASSERT_EQ(ra.size(), 3u);
  EXPECT_EQ(ra, rb);
  for (std::int64_t i : {0L, 99L, 100L, 299L}) {
    const auto x = scans_.Get(other.id, i);
    ASSERT_TRUE(x);
    EXPECT_EQ(x->record.u_mm, RasterRecord(i, 37).u_mm);
    EXPECT_EQ(x->samples[7], SampleValue(i, 7));
  }
}

TEST_P(ScanRepositoryTest, AnEncodedChunkMustFitTheScan) {
  scans_.Create(job_.id, "{}", kSamples, 100, GetParam());
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  EncodedChunk encoded;
  Chunk(0, 10, 10, &records, &samples);
  EXPECT_THROW(encoded.Encode(0, std::span<const ScanRecord>(), {}, GetParam()),
               std::invalid_argument);
  EXPECT_THROW(
      encoded.Encode(0, records, std::span(samples).first(samples.size() - 1),
                     GetParam()),
      std::invalid_argument);
  std::vector<ScanRecord> bad = records;
  bad[3].v_mm = std::nan("");
  try {
    encoded.Encode(40, bad, samples, GetParam());
    ADD_FAILURE() << "a NaN v was encoded";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("record 43"), std::string::npos)
        << e.what();
  }
  // Another compression than the scan's, a gap, another record length.
  const SampleCompression other = GetParam() == SampleCompression::kNone
                                      ? SampleCompression::kBitpack
                                      : SampleCompression::kNone;
  encoded.Encode(0, records, samples, other);
  EXPECT_THROW(scans_.AppendEncoded(job_.id, encoded), std::invalid_argument);
  encoded.Encode(10, records, samples, GetParam());
  EXPECT_THROW(scans_.AppendEncoded(job_.id, encoded), std::invalid_argument);
  encoded.Encode(0, std::span(records).first(5), samples, GetParam());
  EXPECT_THROW(scans_.AppendEncoded(job_.id, encoded), std::invalid_argument);
  EXPECT_THROW(scans_.AppendEncoded("no-such-job", encoded), Error);
  EXPECT_EQ(scans_.Info(job_.id)->records_stored, 0);
  encoded.Encode(0, records, samples, GetParam());
  scans_.AppendEncoded(job_.id, encoded);
  EXPECT_EQ(scans_.Info(job_.id)->records_stored, 10);
}

TEST_P(ScanRepositoryTest, AChunkRolledBackWithItsTransactionLeavesNoTrace) {
  scans_.Create(job_.id, "{}", kSamples, 100, GetParam());
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  Chunk(0, 10, 10, &records, &samples);
  {
    Transaction tx(db_);
    scans_.AppendChunk(job_.id, 0, records, samples);
    // No commit: as if the process died before the checkpoint was written.
  }
  EXPECT_EQ(scans_.Info(job_.id)->records_stored, 0);
  EXPECT_FALSE(scans_.Get(job_.id, 0));
  scans_.AppendChunk(job_.id, 0, records, samples);
  EXPECT_EQ(scans_.Info(job_.id)->records_stored, 10);
}

TEST_P(ScanRepositoryTest, NearestMatchesABruteForceSearch) {
  const int per_line = 41;
  const std::int64_t total = 41 * 25;
  Fill(total, per_line, 100);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(5.0, 35.0), v(15.0, 37.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double qu = u(rng), qv = v(rng);
    double best = 1e300;
    std::int64_t want = -1;
    for (std::int64_t i = 0; i < total; ++i) {
      const ScanRecord r = RasterRecord(i, per_line);
      const double d = std::hypot(r.u_mm - qu, r.v_mm - qv);
      if (d < best) {
        best = d;
        want = i;
      }
    }
    auto got = scans_.Nearest(job_.id, qu, qv);
    ASSERT_TRUE(got);
    const double d = std::hypot(got->record.u_mm - qu, got->record.v_mm - qv);
    EXPECT_DOUBLE_EQ(d, best) << qu << ", " << qv;
    EXPECT_EQ(got->index, want);
    EXPECT_EQ(got->samples[3], SampleValue(want, 3));
  }
  EXPECT_FALSE(scans_.Nearest("no-such-job", 0, 0));
  EXPECT_THROW(scans_.Nearest(job_.id, NAN, 0), std::invalid_argument);
}

// Far off the scanned area the nearest record is still the true nearest (the
// A-scan route answers its distance, and refuses it beyond one pitch).
TEST_P(ScanRepositoryTest, NearestFarOffTheScanIsTheNearestEdgeRecord) {
  const int per_line = 41;
  const std::int64_t total = 41 * 25;  // u 10…30, v 20…32 mm
  Fill(total, per_line, 100);
  for (const auto& [qu, qv] : std::vector<std::pair<double, double>>{
           {9999, 200}, {-500, 26}, {20, -1e6}, {31, 33}, {-1, -1}}) {
    double best = 1e300;
    std::int64_t want = -1;
    for (std::int64_t i = 0; i < total; ++i) {
      const ScanRecord r = RasterRecord(i, per_line);
      const double d = std::hypot(r.u_mm - qu, r.v_mm - qv);
      if (d < best) {
        best = d;
        want = i;
      }
    }
    auto got = scans_.Nearest(job_.id, qu, qv);
    ASSERT_TRUE(got);
    EXPECT_EQ(got->index, want) << qu << ", " << qv;
    EXPECT_DOUBLE_EQ(std::hypot(got->record.u_mm - qu, got->record.v_mm - qv),
                     best);
  }
  // (9999, 200) is nearest to the corner (30, 32): the last record of line 24
  // (even, so walked with u increasing).
  EXPECT_EQ(scans_.Nearest(job_.id, 9999, 200)->index, total - 1);
}

TEST_P(ScanRepositoryTest, ForEachChunkVisitsEveryRecordOnceInOrder) {
  Fill(777, 30, 64);  // 13 chunks, the last of 9 records
  std::int64_t next = 0;
  const std::int64_t visited =
      scans_.ForEachChunk(job_.id, [&](const ScanChunkView& chunk) {
        EXPECT_EQ(chunk.first_record, next);
        ASSERT_EQ(chunk.samples.size(), chunk.records.size() * kSamples);
        for (std::size_t i = 0; i < chunk.records.size(); ++i) {
          const std::int64_t index = next + static_cast<std::int64_t>(i);
          const ScanRecord want = RasterRecord(index, 30);
          EXPECT_EQ(chunk.records[i].u_mm, want.u_mm);
          EXPECT_EQ(chunk.records[i].v_mm, want.v_mm);
          EXPECT_EQ(chunk.records[i].line, want.line);
          for (int j = 0; j < kSamples; ++j)
            ASSERT_EQ(chunk.samples[i * kSamples + j], SampleValue(index, j))
                << "record " << index << " sample " << j;
        }
        next += static_cast<std::int64_t>(chunk.records.size());
      });
  EXPECT_EQ(visited, 777);
  EXPECT_EQ(next, 777);
}

// A window of samples: every record's samples in it are those stored, in
// every codec (the others are only decoded when the codec cannot skip
// them); a window past the record's end is cut to it.
TEST_P(ScanRepositoryTest, ForEachChunkInAWindowGivesTheSamplesThere) {
  Fill(777, 30, 64);
  for (const SampleWindow window :
       {SampleWindow{0, 1}, SampleWindow{13, 20}, SampleWindow{31, 2},
        SampleWindow{40, 100}, SampleWindow{49, 1}, SampleWindow{50, 5},
        SampleWindow{}}) {
    std::int64_t next = 0;
    scans_.ForEachChunk(
        job_.id,
        [&](const ScanChunkView& chunk) {
          ASSERT_EQ(chunk.samples.size(), chunk.records.size() * kSamples);
          for (std::size_t i = 0; i < chunk.records.size(); ++i) {
            const std::int64_t index = next + static_cast<std::int64_t>(i);
            for (int j = static_cast<int>(window.first);
                 j < kSamples &&
                 static_cast<std::size_t>(j) - window.first < window.count;
                 ++j)
              ASSERT_EQ(chunk.samples[i * kSamples + j], SampleValue(index, j))
                  << "record " << index << " sample " << j;
          }
          next += static_cast<std::int64_t>(chunk.records.size());
        },
        {}, window);
    EXPECT_EQ(next, 777);
  }
}

// The records alone, without reading the samples: the same records in the
// same chunks, and a chunk whose samples are damaged still reads.
TEST_P(ScanRepositoryTest, ForEachChunkRecordsReadsTheRecordsWithoutSamples) {
  Fill(777, 30, 64);
  std::vector<ScanRecord> with, without;
  std::vector<std::int64_t> firsts_with, firsts_without;
  scans_.ForEachChunk(job_.id, [&](const ScanChunkView& chunk) {
    firsts_with.push_back(chunk.first_record);
    with.insert(with.end(), chunk.records.begin(), chunk.records.end());
  });
  db_.Execute("UPDATE scan_samples SET data = x'00'");
  const std::int64_t visited = scans_.ForEachChunkRecords(
      job_.id,
      [&](const ScanChunkView& chunk) {
        EXPECT_TRUE(chunk.samples.empty());
        firsts_without.push_back(chunk.first_record);
        without.insert(without.end(), chunk.records.begin(),
                       chunk.records.end());
      },
      {64, std::numeric_limits<std::int64_t>::max()});
  EXPECT_EQ(visited, 777 - 64);
  ASSERT_EQ(firsts_without.size() + 1, firsts_with.size());
  for (std::size_t k = 0; k < firsts_without.size(); ++k)
    EXPECT_EQ(firsts_without[k], firsts_with[k + 1]);
  ASSERT_EQ(without.size() + 64, with.size());
  for (std::size_t i = 0; i < without.size(); ++i) {
    EXPECT_EQ(without[i].u_mm, with[i + 64].u_mm);
    EXPECT_EQ(without[i].v_mm, with[i + 64].v_mm);
    EXPECT_EQ(without[i].line, with[i + 64].line);
    EXPECT_EQ(without[i].flags, with[i + 64].flags);
  }
  EXPECT_THROW(scans_.ForEachChunk(job_.id, [](const ScanChunkView&) {}),
               Error);
}

TEST_P(ScanRepositoryTest, RangesThatTileTheRecordsVisitEveryChunkOnce) {
  Fill(777, 30, 64);  // chunks start at 0, 64, ..., 768
  // Cut inside chunks and at their starts: a chunk belongs to the range its
  // first record lies in.
  const std::vector<std::int64_t> cuts = {0, 1, 64, 200, 700, 768, 769};
  std::vector<std::int64_t> firsts;
  std::int64_t records = 0;
  for (std::size_t k = 0; k < cuts.size(); ++k) {
    const ScanChunkRange range{cuts[k],
                               k + 1 < cuts.size()
                                   ? cuts[k + 1]
                                   : std::numeric_limits<std::int64_t>::max()};
    records += scans_.ForEachChunk(
        job_.id,
        [&](const ScanChunkView& chunk) {
          EXPECT_GE(chunk.first_record, range.first_record);
          EXPECT_LT(chunk.first_record, range.end_record);
          firsts.push_back(chunk.first_record);
          EXPECT_EQ(chunk.samples[5 * kSamples + 3],
                    SampleValue(chunk.first_record + 5, 3));
        },
        range);
  }
  EXPECT_EQ(records, 777);
  ASSERT_EQ(firsts.size(), 13u);
  for (std::size_t k = 0; k < firsts.size(); ++k)
    EXPECT_EQ(firsts[k], 64 * static_cast<std::int64_t>(k));
  EXPECT_EQ(
      scans_.ForEachChunk(job_.id, [](const ScanChunkView&) {}, {100, 120}), 0);
}

TEST_P(ScanRepositoryTest, AStoredChunkThatDoesNotDecodeIsAnError) {
  Fill(100, 10, 50);
  db_.Execute(
      "CREATE TEMP TABLE kept AS SELECT c.id, c.records, s.raw_bytes, "
      "s.data FROM scan_chunks c JOIN scan_samples s ON s.chunk_id = "
      "c.id");
  const auto restore = [&] {
    db_.Execute(
        "UPDATE scan_chunks SET records = (SELECT records FROM kept WHERE "
        "kept.id = scan_chunks.id)");
    db_.Execute(
        "UPDATE scan_samples SET raw_bytes = (SELECT raw_bytes FROM kept WHERE "
        "kept.id = chunk_id), data = (SELECT data FROM kept WHERE kept.id = "
        "chunk_id)");
  };
  const auto pass = [&] {
    return scans_.ForEachChunk(job_.id, [](const ScanChunkView&) {});
  };
  const std::string first =
      "(SELECT id FROM scan_chunks WHERE first_record = 0)";
  // A record blob one byte short, samples cut in half, a wrong raw size.
  for (const std::string& damage :
       {"UPDATE scan_chunks SET records = substr(records, 1, length(records) "
        "- 1) WHERE id = " +
            first,
        "UPDATE scan_samples SET data = substr(data, 1, length(data) / 2) "
        "WHERE chunk_id = " +
            first,
        "UPDATE scan_samples SET raw_bytes = raw_bytes - 2 WHERE chunk_id = " +
            first}) {
    SCOPED_TRACE(damage);
    db_.Execute(damage);
    EXPECT_THROW(pass(), Error);
    restore();
  }
  // Nothing else was harmed: the pass reads every record again.
  EXPECT_EQ(pass(), 100);
}

TEST_P(ScanRepositoryTest, DeletingTheJobDeletesTheScan) {
  Fill(300, 30, 100);
  ASSERT_TRUE(jobs_.Delete(job_.id));
  EXPECT_FALSE(scans_.Info(job_.id));
  EXPECT_EQ(db_.QueryInt64("SELECT COUNT(*) FROM scan_chunks"), 0);
  EXPECT_EQ(db_.QueryInt64("SELECT COUNT(*) FROM scan_samples"), 0);
}

INSTANTIATE_TEST_SUITE_P(Compression, ScanRepositoryTest,
                         ::testing::Values(SampleCompression::kNone,
                                           SampleCompression::kZstd,
                                           SampleCompression::kBitpack),
                         [](const auto& info) {
                           return std::string(ToString(info.param));
                         });

TEST(ScanRepositoryFileTest, RepeatedScansDoNotGrowTheFileWithoutBound) {
  TempDir dir;
  const std::string path = dir.File("scans.db");
  Database db = OpenAndMigrate(path);
  JobRepository jobs(db);
  ScanRepository scans(db);
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  std::vector<std::int64_t> sizes;
  for (int round = 0; round < 6; ++round) {
    JobRecord job =
        jobs.Insert({.mode = "through_transmission", .request_json = "{}"});
    scans.Create(job.id, "{}", kSamples, 2000, SampleCompression::kNone);
    for (std::int64_t first = 0; first < 2000; first += 250) {
      Chunk(first, 250, 50, &records, &samples);
      scans.AppendChunk(job.id, first, records, samples);
    }
    ASSERT_TRUE(jobs.Delete(job.id));
    db.IncrementalVacuum();
    db.Checkpoint();
    sizes.push_back(
        static_cast<std::int64_t>(std::filesystem::file_size(path)));
  }
  // After the first round the file returns to the same size: freed pages go
  // back to the file system (auto_vacuum = INCREMENTAL).
  for (std::size_t i = 1; i < sizes.size(); ++i)
    EXPECT_LE(sizes[i], sizes[0]) << "round " << i;
  EXPECT_EQ(db.QueryInt64("PRAGMA freelist_count"), 0);
}

TEST(ScanRepositoryFileTest, AChunkCommitWritesNoTemporaryFile) {
  // As the scan's storing thread commits a chunk: the records, the samples
  // and the job's checkpoint in one transaction, on a file with a scan in
  // it already. The statement journals the INSERTs need stay in memory.
  testing::SubJournalCounter counter;
  TempDir dir;
  Database db = OpenAndMigrate(dir.File("chunks.db"));
  JobRepository jobs(db);
  ScanRepository scans(db);
  const JobRecord job =
      jobs.Insert({.mode = "through_transmission", .request_json = "{}"});
  scans.Create(job.id, "{}", kSamples, 4000, SampleCompression::kBitpack);
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  for (std::int64_t first = 0; first < 4000; first += 500) {
    Chunk(first, 500, 50, &records, &samples);
    Transaction tx(db);
    scans.AppendChunk(job.id, first, records, samples);
    ASSERT_TRUE(jobs.SaveCheckpoint(
        job.id, "{\"records\":" + std::to_string(first + 500) + "}"));
    tx.Commit();
  }
  EXPECT_EQ(scans.Info(job.id)->records_stored, 4000);
  EXPECT_EQ(counter.files(), 0);
}

// The acquisition's records are stored as ScanRecordOf gives them: the
// poses as position and unit quaternion (w, x, y, z), the joints, flags and
// statistics; encoding them packs what encoding their stored form packs.
TEST(ScanRecordOf, StoresTheRecordTheAcquisitionEmitted) {
  hw::Record r;
  r.index = 7;
  r.time_s = 1.25;
  r.line = 3;
  r.flags = 2;
  r.u_mm = 150.5;
  r.v_mm = 200;
  r.positioner_rad = 0.5;
  r.X_WTM = Eigen::Translation3d(1, 2, 3) *
            Eigen::AngleAxisd(0.5 * M_PI, Eigen::Vector3d::UnitZ());
  r.X_WTS = Eigen::Isometry3d::Identity();
  for (int j = 0; j < 6; ++j) {
    r.q_master[j] = 0.1 * j;
    r.q_slave[j] = -0.1 * j;
  }
  r.saturated_samples = 4;
  r.min_count = -100;
  r.max_count = 120;
  const ScanRecord s = ScanRecordOf(r);
  EXPECT_EQ(s.time_s, 1.25);
  EXPECT_EQ(s.line, 3);
  EXPECT_EQ(s.flags, 2u);
  EXPECT_EQ(s.p_W_TM[2], 3);
  EXPECT_NEAR(s.q_W_TM[0], std::sqrt(0.5), 1e-15);  // w of 90° about z
  EXPECT_NEAR(s.q_W_TM[3], std::sqrt(0.5), 1e-15);
  EXPECT_EQ(s.q_W_TS[0], 1);
  EXPECT_EQ(s.joints_master_rad[5], 0.5);
  EXPECT_EQ(s.joints_slave_rad[2], -0.2);
  EXPECT_EQ(s.max_count, 120);
  const std::vector<std::int16_t> samples(10, 5);
  EncodedChunk emitted, stored;
  emitted.Encode(7, std::span<const hw::Record>(&r, 1), samples,
                 SampleCompression::kBitpack);
  stored.Encode(7, std::span<const ScanRecord>(&s, 1), samples,
                SampleCompression::kBitpack);
  ASSERT_EQ(emitted.packed_records().size(), kScanRecordBytes);
  EXPECT_TRUE(std::equal(emitted.packed_records().begin(),
                         emitted.packed_records().end(),
                         stored.packed_records().begin()));
  EXPECT_EQ(emitted.u_min(), 150.5);
}

}  // namespace
}  // namespace utcell::storage
