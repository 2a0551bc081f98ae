#pragma once

// What a job needs, estimated before any work from its spec and the
// raster's counts: the memory of each stage, the bytes it stores, the chunks
// its records are stored in. POST /api/v1/jobs refuses what cannot fit
// (422, 507) with these figures.

#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "api/context.h"
#include "engine/planning/estimate.h"
#include "hw/streamed_program.h"
#include "storage/database.h"
#include "storage/scan_repository.h"
#include "storage/trajectory_file.h"

namespace utcell::jobs {

/// The server's job limits as the planner's estimate limits.
planning::EstimateLimits ScanLimits(const api::ApiContext& context);

/// Points paired, solved, checked and encoded together while planning: the
/// planning stage's memory besides the raster's lines (4096 × 296 B of
/// paired points, their collisions, and one section of their encoding at a
/// time, at most 4096 × 116 B).
inline constexpr std::size_t kPlanBlockPoints = 4096;

/// The bytes a batch of plan points (hw::kPointReadBatch) takes to read
/// back from trajectory.bin: frame, positioner angle, both arms' joints.
inline constexpr std::size_t kTrajectoryReadBytes =
    hw::kPointReadBatch *
    (storage::TrajectoryLayout::kPointBytes + sizeof(double) +
     2 * storage::TrajectoryLayout::kJointBytes);

/// The C-scan artifacts' bytes a cell (a bound from their encodings):
/// cscan3d.ply 53 and cscan3d.glb 52 (a vertex and two triangles),
/// cscan.json and cscan_tof.json about 10 each, cscan.csv about 10.
inline constexpr std::size_t kCscanArtifactBytesPerCell = 140;

/// What a raster scan job holds at each stage's peak, in bytes, estimated
/// before any work from the raster's counts and the sizes of what each stage
/// keeps: what grows with the scan, not the server's own memory (libraries,
/// database caches, about 50 MiB). Each figure is the sum of the arrays that
/// are alive together at that stage's peak:
///  - planning: a trigger bit a plan point (lead points included), and two
///    blocks of the plan, one paired while the other is checked and encoded
///    (kPlanBlockPoints)
///    beside two lines of the raster's points, the same at any length;
///  - cell set-up: the streamed programs' window and the batches of points
///    it reads (hw::ProgramWindowBytes), the same at any length, and a
///    trigger bit a point; with `points_in_memory` (a server without a
///    database file) the points too;
///  - scanning: that, and the acquisition's chunk buffers with their
///    encodings;
///  - imaging: per C-scan cell (about one per A-scan) the two grids being
///    built, or the two C-scans and a double a cell beside them (the mesh
///    and the text artifacts are encoded a row at a time).
/// A plan job has the planning stage alone. What is not modelled is about
/// 15–25 MiB a stage (threads, the job's connections and caches), and what
/// malloc keeps of the earlier stages while imaging: the figures are the
/// part that scales, for refusing what cannot fit, not a bound
/// (tests/bench/README.md compares them with the tube's measured peaks).
struct JobMemoryEstimate {
  double planning = 0;
  double cell_setup = 0;
  double scanning = 0;
  double imaging = 0;
  /// Of planning: the uploaded programs' import (EstimateProgramImport).
  double program_import = 0;
  double peak() const;
  nlohmann::json json() const;  ///< {"peak_bytes", "planning_bytes", ...}
};
/// The estimate for `raster`, a scan job when `scan` (else a plan job),
/// acquiring in chunks of `chunk_records`. Never throws.
/// A scan on uploaded programs: what their execution with VAL3's motion
/// holds (hw::ExecutedPrograms, from planning to the job's end).
struct ExecutedProgramsEstimate {
  double setpoints = 0;  ///< waypoints: the cycles and the targets' events
  double targets = 0;    ///< the programs' moves (the larger arm's)
};
/// From the upload's summary (its arms' `movel_seconds` and `targets`,
/// api::ApplicationSummary) at the controllers' cycle: the longer arm's
/// movel time (×1.1 for its holds and movejs, not in it) over the cycle,
/// and two waypoints a target (its pass, a departure). nullopt for a summary
/// without them (an upload stored before they were counted). Never throws.
std::optional<ExecutedProgramsEstimate> EstimateExecutedPrograms(
    const std::string& summary_json, double cycle_s);

/// A scan on uploaded programs: what its planning holds while it reads the
/// stored zip again (jobs::ProgramMotion), at that read's peak: both
/// robots' extracted texts, with the zip while they are extracted, or with
/// the reader's data (the parsed points and the steps, which point into the
/// texts) once it has read them. Measured on the tube's programs
/// (tests/bench/bench_programs.cc, BM_ImportVal3Tube, docs/programs.md).
/// A step: its vector's bytes as read (capacity × sizeof(Val3Step)), 166
/// a step there; a point: the rest of the reader's peak over the points, 71.
inline constexpr double kImportBytesPerPoint = 71;
inline constexpr double kImportBytesPerStep = 166;
/// An upload stored before its summary counted what it extracts: its texts
/// are taken as this many times its zip (VAL3 XML compresses about 20–40
/// times; the tube's synthetic programs 6), at most api::ProgramZipLimits's
/// total (512 MiB), and its reader's data as this share of its texts (the
/// tube's programs': 167 MB of data for 166 MB of texts).
inline constexpr double kImportZipRatioBound = 40;
inline constexpr double kImportReaderBytesPerTextByte = 1.0;
struct ProgramImportEstimate {
  double bytes = 0;       ///< at the import's peak
  bool from_zip = false;  ///< bounded from the zip's size (an older upload)
};
/// From the upload's summary (its arms' `extracted_bytes`, `points`,
/// `steps`, api::ApplicationSummary) and its zip's size; an upload whose
/// summary lacks them from the zip's size (kImportZipRatioBound). Never
/// throws.
ProgramImportEstimate EstimateProgramImport(const std::string& summary_json,
                                            std::int64_t zip_bytes);

/// `program_import_bytes`: the import of uploaded programs, added to the
/// planning stage (0: none).
JobMemoryEstimate EstimateJobMemory(
    const planning::RasterEstimate& raster, bool scan,
    std::size_t chunk_records, bool points_in_memory,
    const std::optional<ExecutedProgramsEstimate>& executed = std::nullopt,
    double program_import_bytes = 0);
/// Refuses (api::ApiError 422 naming "/scan", with `estimate_json` and the
/// memory estimate as members) a job whose estimated peak exceeds
/// `max_bytes`; 0: no limit. Adds "memory" to `estimate_json` either way.
void CheckJobMemory(const JobMemoryEstimate& memory, std::uint64_t max_bytes,
                    nlohmann::json& estimate_json);

/// The most sample bytes one chunk of records holds (8 MiB): what bounds the
/// acquisition's chunk buffers, and what a GET of one A-scan reads (its
/// chunk), whatever the record length.
inline constexpr std::size_t kMaxChunkSampleBytes = std::size_t{8} << 20;
/// Records per chunk for A-scans of `samples_per_record` int16 samples:
/// `max_records`, or fewer (at least 1) when their samples would exceed
/// kMaxChunkSampleBytes: 1024 records of 1000 samples take 2 MiB, while
/// 1024 of the longest record the API takes (250 MHz × 1000 µs) would take
/// 500 MiB. Never throws.
std::size_t ChunkRecords(double samples_per_record, std::size_t max_records);

/// Bytes one stored record takes besides its samples.
inline constexpr std::int64_t kStoredRecordOverheadBytes =
    static_cast<std::int64_t>(storage::kScanRecordBytes);

/// What a scan stores: its records (disk_bytes), the plan's trajectory.bin
/// and the C-scan artifacts.
struct ScanStorageEstimate {
  std::uint64_t disk = 0;        ///< the records
  std::uint64_t trajectory = 0;  ///< trajectory.bin
  std::uint64_t cscans = 0;      ///< the meshes, JSON and CSV
};
/// The bytes the scan of `estimate` stores. Never throws.
ScanStorageEstimate EstimateScanStorage(
    const planning::RasterEstimate& estimate);
/// Refuses (api::ApiError 507, with `estimate_json`) a scan whose bytes do
/// not fit: the file system's free space, where trajectory.bin and the C-scan
/// artifacts count three times (in the database, in the WAL until it is
/// checkpointed, and in a spill file while each is copied) beside 64 MiB for
/// SQLite's WAL and temporary files; and with `max_db_bytes` the quota's,
/// where the WAL is not counted. The smaller decides.
void CheckScanStorage(storage::Database& db, std::uint64_t max_db_bytes,
                      const ScanStorageEstimate& estimate,
                      const nlohmann::json& estimate_json);

}  // namespace utcell::jobs
