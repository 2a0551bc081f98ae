#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "api/context.h"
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

/// The "emulation" block (shared/API.md) as the emulator's options; the
/// request must have been validated by ScanJobMode.
hw::EmulationOptions EmulationFromRequest(const nlohmann::json& request);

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
/// trajectory.bin (WriteScanTrajectory) a window of points at a time:
/// hw::MotionFromCellPlan of the plan it was written from, bit for bit, but
/// with the paired trajectory already released (a scan job's cell set-up
/// would otherwise hold both: 296 and 128 bytes a point). Checks nothing of
/// the points: run hw::CheckCellPlan on the plan first. Throws
/// StageError("scanning") when the job has no trajectory.bin or it does not
/// hold `points` points with the positioner angles and the master's and the
/// slave's joints, and storage::Error when reading fails.
hw::PlannedMotion MotionFromStoredTrajectory(storage::Database& db,
                                             const std::string& job_id,
                                             const cell::CellModel& cell,
                                             std::size_t points,
                                             double speed_mm_per_s);

/// Bytes one stored record takes besides its samples.
inline constexpr std::int64_t kStoredRecordOverheadBytes =
    static_cast<std::int64_t>(storage::kScanRecordBytes);

}  // namespace utcell::server
