#include "server/jobs/estimates.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "api/live_scan.h"
#include "api/problem.h"
#include "api/program_zip.h"
#include "engine/cell/checks.h"
#include "engine/cell/pairing.h"
#include "hw/program_execution.h"
#include "server/jobs/plan_pipeline.h"
#include "server/jobs/spill_file.h"

namespace utcell::jobs {
namespace {

// Chunks of long records hold fewer of them: at most 8 MiB of samples, at
// least one record, never more than asked.
TEST(ChunkRecords, BoundTheSamplesOfAChunk) {
  EXPECT_EQ(ChunkRecords(1000, 1024), 1024u);  // 2 MiB: as asked
  EXPECT_EQ(ChunkRecords(1000, 64), 64u);
  EXPECT_EQ(ChunkRecords(250'000, 1024), 16u);  // 250 MHz × 1000 µs
  EXPECT_LE(ChunkRecords(250'000, 1024) * 250'000 * 2, kMaxChunkSampleBytes);
  EXPECT_EQ(ChunkRecords(1e12, 1024), 1u);
  EXPECT_EQ(ChunkRecords(0, 1024), 1024u);
  EXPECT_EQ(ChunkRecords(1000, 0), 1u);
  // The memory estimate takes the same chunks: the buffers of the longest
  // records stay within a few hundred MiB.
  planning::RasterEstimate raster;
  raster.points = 1000;
  raster.samples_per_ascan = 250'000;
  EXPECT_LT(EstimateJobMemory(raster, true, ChunkRecords(250'000, 1024), false)
                .scanning,
            512.0 * (1 << 20));
}

// What grows with the scan grows in proportion to its points; the chunk
// buffers and the streamed programs' window do not. The scan stages hold a
// trigger bit a point, and the points themselves on a server without a
// database file. A plan job has the planning stage alone.
TEST(JobMemoryEstimate, GrowsWithThePointsBesideTheConstantBuffers) {
  planning::RasterEstimate raster;
  raster.points = 100'000;
  raster.lead_points = 2'000;
  raster.samples_per_ascan = 1000;
  planning::RasterEstimate twice = raster;
  twice.points *= 2;
  twice.lead_points *= 2;
  planning::RasterEstimate none = raster;
  none.points = none.lead_points = 0;
  const JobMemoryEstimate a = EstimateJobMemory(raster, true, 1024, false);
  const JobMemoryEstimate b = EstimateJobMemory(twice, true, 1024, false);
  const JobMemoryEstimate z = EstimateJobMemory(none, true, 1024, false);
  // Planning holds a trigger bit a point beside one block of the plan.
  EXPECT_DOUBLE_EQ(b.planning - a.planning, 102'000 / 8.0);
  EXPECT_DOUBLE_EQ(b.imaging, 2 * a.imaging);
  EXPECT_GT(z.scanning, 1024 * 4000);  // the buffers, at least one chunk's
  EXPECT_GE(z.cell_setup, static_cast<double>(hw::ProgramWindowBytes()));
  // A trigger bit a point beside the constant parts.
  EXPECT_DOUBLE_EQ(a.cell_setup - z.cell_setup, 102'000 / 8.0);
  EXPECT_DOUBLE_EQ(b.scanning - z.scanning, 2 * (a.scanning - z.scanning));
  // The chunk buffers beside the cell's set-up, and the live scan's samples.
  EXPECT_DOUBLE_EQ((a.scanning - a.cell_setup) - (z.scanning - z.cell_setup),
                   100'000.0 * sizeof(api::LiveSample));
  const JobMemoryEstimate in_memory =
      EstimateJobMemory(raster, true, 1024, true);
  EXPECT_DOUBLE_EQ(in_memory.cell_setup - a.cell_setup,
                   102'000.0 * sizeof(hw::PlannedPoint));
  // The triggers a point; two blocks of paired points, one block's
  // collisions and encoding, the pairing's samples and the spill file's copy
  // piece; the raster two lines at a time.
  planning::RasterEstimate with_lines = raster;
  with_lines.lines = 100;
  const JobMemoryEstimate lined =
      EstimateJobMemory(with_lines, true, 1024, false);
  const double block = kPlanBlockPoints;
  EXPECT_DOUBLE_EQ(
      lined.planning,
      102'000 * 0.125 +
          block * (2 * sizeof(cell::PairedPoint) +
                   storage::kScanTrajectoryMaxPointBytes) +
          static_cast<double>(
              cell::TrajectoryChecker::BlockBytes(kPlanBlockPoints)) +
          64 * sizeof(cell::PairedPoint) +
          static_cast<double>(kSpillCopyPieceBytes) +
          2 * 1020 *
              (sizeof(planning::RasterPoint) + sizeof(parts::LineSample)) +
          100 * sizeof(planning::RasterLine));
  // Well under what the 102 k paired points alone took before (30 MB).
  EXPECT_LT(lined.planning, 8e6);
  EXPECT_EQ(a.peak(),
            std::max({a.planning, a.cell_setup, a.scanning, a.imaging}));
  const JobMemoryEstimate plan = EstimateJobMemory(raster, false, 1024, false);
  EXPECT_EQ(plan.planning, a.planning);
  EXPECT_EQ(plan.scanning, 0);
  EXPECT_EQ(plan.peak(), plan.planning);
  nlohmann::json json = {{"points", 1}};
  CheckJobMemory(a, 0, json);  // no limit
  EXPECT_EQ(json["memory"]["peak_bytes"], static_cast<std::int64_t>(a.peak()));
  EXPECT_THROW(CheckJobMemory(a, 1000, json), api::ApiError);
  CheckJobMemory(a, static_cast<std::uint64_t>(a.peak()) + 1, json);
}

// The bytes a scan stores: its records, trajectory.bin (412 bytes a plan
// point and its header) and the C-scan artifacts (140 bytes a cell).
// Uploaded programs' setpoints, from the upload's summary: 1.1 × the longer
// arm's movel time over the cycle plus two a move, their bytes held in every
// stage from the end of planning on; a summary without movel_seconds (an
// upload stored before it was counted) or a bad one counts none.
TEST(JobMemoryEstimate, CountsTheExecutedSetpointsOfUploadedPrograms) {
  const nlohmann::json summary = {
      {"robots",
       {{"master",
         {{"movel_seconds", 100.0},
          {"targets", 900},
          {"moves", {{"movel", 1000}, {"movej", 1}}}}},
        {"slave",
         {{"movel_seconds", 80.0},
          {"targets", 900},
          {"moves", {{"movel", 1000}, {"movej", 1}}}}}}}};
  const auto e = EstimateExecutedPrograms(summary.dump(), 0.004);
  ASSERT_TRUE(e.has_value());
  EXPECT_DOUBLE_EQ(e->targets, 1001);
  EXPECT_DOUBLE_EQ(e->setpoints, 1.1 * 100.0 / 0.004 + 2 * 1001);
  nlohmann::json old = summary;
  old["robots"]["slave"].erase("movel_seconds");
  EXPECT_FALSE(EstimateExecutedPrograms(old.dump(), 0.004).has_value());
  EXPECT_FALSE(EstimateExecutedPrograms("not json", 0.004).has_value());
  EXPECT_FALSE(EstimateExecutedPrograms(summary.dump(), 0).has_value());
  planning::RasterEstimate raster;
  raster.points = 1000;
  raster.samples_per_ascan = 1000;
  const JobMemoryEstimate without = EstimateJobMemory(raster, true, 64, false);
  const JobMemoryEstimate with = EstimateJobMemory(raster, true, 64, false, e);
  const double held =
      e->setpoints * sizeof(hw::ExecutedWaypoint) + e->targets * sizeof(double);
  EXPECT_DOUBLE_EQ(with.cell_setup - without.cell_setup, held);
  EXPECT_DOUBLE_EQ(with.scanning - without.scanning, held);
  EXPECT_DOUBLE_EQ(with.imaging - without.imaging, held);
  EXPECT_GT(with.planning - without.planning, held);
  EXPECT_GT(with.peak(), without.peak() + held * 0.99);
}

// Uploaded programs read again at planning: both robots' extracted texts
// and, beside them, the zip or the reader's data (points and steps at their
// measured sizes), whichever is larger, from the upload's summary; an older
// summary without them bounded from the zip's size. In planning only, and
// named in the refusal.
TEST(JobMemoryEstimate, CountsTheImportOfUploadedPrograms) {
  const nlohmann::json summary = {{"robots",
                                   {{"master",
                                     {{"extracted_bytes", 3'000'000},
                                      {"points", 20'000},
                                      {"steps", 50'000}}},
                                    {"slave",
                                     {{"extracted_bytes", 2'000'000},
                                      {"points", 10'000},
                                      {"steps", 40'000}}}}}};
  const ProgramImportEstimate e = EstimateProgramImport(summary.dump(), 1000);
  EXPECT_FALSE(e.from_zip);
  const double reader =
      30'000 * kImportBytesPerPoint + 90'000 * kImportBytesPerStep;
  EXPECT_DOUBLE_EQ(e.bytes, 5'000'000 + reader);
  // A zip larger than the reader's data: the extraction's peak.
  EXPECT_DOUBLE_EQ(EstimateProgramImport(summary.dump(), 40'000'000).bytes,
                   5'000'000 + 40'000'000.0);
  nlohmann::json old = summary;
  old["robots"]["slave"].erase("steps");
  const ProgramImportEstimate bound = EstimateProgramImport(old.dump(), 1000);
  EXPECT_TRUE(bound.from_zip);
  EXPECT_DOUBLE_EQ(bound.bytes, kImportZipRatioBound * 1000 *
                                    (1 + kImportReaderBytesPerTextByte));
  const double most =
      static_cast<double>(api::ProgramZipLimits{}.max_total_bytes);
  EXPECT_DOUBLE_EQ(EstimateProgramImport("not json", 64 << 20).bytes,
                   most * (1 + kImportReaderBytesPerTextByte));
  planning::RasterEstimate raster;
  raster.points = 1000;
  raster.samples_per_ascan = 1000;
  const JobMemoryEstimate without = EstimateJobMemory(raster, true, 64, false);
  const JobMemoryEstimate with =
      EstimateJobMemory(raster, true, 64, false, std::nullopt, e.bytes);
  EXPECT_DOUBLE_EQ(with.planning - without.planning, e.bytes);
  EXPECT_DOUBLE_EQ(with.program_import, e.bytes);
  EXPECT_DOUBLE_EQ(with.cell_setup, without.cell_setup);
  EXPECT_DOUBLE_EQ(with.scanning, without.scanning);
  EXPECT_DOUBLE_EQ(with.imaging, without.imaging);
  nlohmann::json json = nlohmann::json::object();
  CheckJobMemory(without, static_cast<std::uint64_t>(with.peak()) - 1, json);
  try {
    CheckJobMemory(with, static_cast<std::uint64_t>(with.peak()) - 1, json);
    ADD_FAILURE() << "not refused";
  } catch (const api::ApiError& err) {
    EXPECT_NE(std::string(err.what()).find("uploaded programs' import"),
              std::string::npos)
        << err.what();
  }
}

TEST(ScanStorageEstimate, CountsTheRecordsTheTrajectoryAndTheCscans) {
  planning::RasterEstimate raster;
  raster.points = 1000;
  raster.lead_points = 20;
  raster.ascan_bytes = 1000 * 2000;
  const ScanStorageEstimate e = EstimateScanStorage(raster);
  EXPECT_EQ(e.disk, 1000u * (2000 + storage::kScanRecordBytes));
  EXPECT_EQ(e.trajectory, storage::EstimateScanTrajectoryBytes(1020));
  EXPECT_EQ(e.cscans, 1000u * kCscanArtifactBytesPerCell);
}

}  // namespace
}  // namespace utcell::jobs
