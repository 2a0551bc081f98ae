#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "api/context.h"
#include "engine/planning/estimate.h"
#include "hw/emulation.h"
#include "server/pipeline.h"
#include "server/plan_pipeline.h"
#include "storage/scan_repository.h"

namespace utcell::server {

/// Mode "through_transmission" (seed 000): planning and the cell checks as a
/// plan job, then the emulated acquisition (both controllers, the position
/// board, pulser and digitizer) with every A-scan stored with its position in
/// chunks, each chunk in one transaction with the job's checkpoint. A job
/// interrupted by a crash or a shutdown resumes from its last committed chunk:
/// planning and emulation are deterministic, so the records after it are the
/// ones the first run would have stored. Results: the trajectory and report
/// of the plan, "acquisition.json" (trigger statistics), the A-scans
/// (GET /ascans).
class ScanPipeline : public Pipeline {
 public:
  struct Options {
    storage::SampleCompression compression = storage::SampleCompression::kNone;
    /// Records per chunk at most (ChunkRecords takes fewer for long ones).
    std::size_t chunk_records = 1024;
    /// --max-db-bytes (0: none): caps the scan file at what the quota
    /// leaves, and the database file's later writes with the scan counted.
    std::uint64_t max_db_bytes = 0;
  };
  ScanPipeline() = default;
  explicit ScanPipeline(Options options) : options_(options) {}
  void Run(JobContext& context) override;

 private:
  Options options_;
};

/// Validation and estimate of a through-transmission job: part, scan, cell,
/// ultrasound and emulation blocks; the point and byte limits (422 with the
/// estimate); the free disk space for the estimated records (507).
api::JobMode ScanJobMode();

/// The acquisition settings that make one stored A-scan interpretable alone:
/// probes, water paths, materials, wall, gain, sample rate, start, record
/// length and units.
nlohmann::json AcquisitionSettingsJson(const hw::EmulatedCellConfig& config,
                                       const ScanPlan& plan,
                                       int samples_per_record);

/// The sampling pitch the planner actually used along the lines (the median
/// over lines; each line spreads its points evenly, at or slightly above the
/// requested pitch): the position board's trigger increment on the surface.
double ActualSamplingPitchMm(const ScanPlan& plan);

/// The cell motion of a planned raster scan read back from the job's stored
/// trajectory.bin (ScanTrajectoryEncoder) a window of points at a time:
/// hw::MotionFromCellPlan of the plan it was written from, bit for bit,
/// without the paired trajectory, which the planner never holds whole.
/// Checks nothing of the points: the planner ran hw::CheckCellPlanPoints on
/// them (ScanPlan::motion_error). Throws
/// StageError("scanning") when the job has no trajectory.bin or it does not
/// hold `points` points with the positioner angles and the master's and the
/// slave's joints, and storage::Error when reading fails.
hw::PlannedMotion MotionFromStoredTrajectory(storage::Database& db,
                                             const std::string& job_id,
                                             const cell::CellModel& cell,
                                             std::size_t points,
                                             double speed_mm_per_s);

/// The C-scan artifacts' bytes a cell (a bound from their encodings):
/// cscan3d.ply 53 and cscan3d.glb 52 (a vertex and two triangles),
/// cscan.json and cscan_tof.json about 10 each, cscan.csv about 10.
inline constexpr std::size_t kCscanArtifactBytesPerCell = 140;

/// What a raster scan job holds at each stage's peak, in bytes, estimated
/// before any work from the raster's counts and the sizes of what each stage
/// keeps: what grows with the scan, not the server's own memory (libraries,
/// database caches, about 50 MiB). Each figure is the sum of the arrays that
/// are alive together at that stage's peak:
///  - planning: a trigger bit a plan point (lead points included), and one
///    block of the plan paired, checked and encoded (kPlanBlockPoints)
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
  double peak() const;
  nlohmann::json json() const;  ///< {"peak_bytes", "planning_bytes", ...}
};
/// The estimate for `raster`, a scan job when `scan` (else a plan job),
/// acquiring in chunks of `chunk_records`. Never throws.
JobMemoryEstimate EstimateJobMemory(const planning::RasterEstimate& raster,
                                    bool scan, std::size_t chunk_records,
                                    bool points_in_memory);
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

}  // namespace utcell::server
