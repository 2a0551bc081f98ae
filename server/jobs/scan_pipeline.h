#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "api/context.h"
#include "engine/planning/estimate.h"
#include "hw/emulation.h"
#include "server/jobs/pipeline.h"
#include "server/jobs/plan_pipeline.h"
#include "storage/acquisition_settings.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {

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
storage::AcquisitionSettings AcquisitionSettingsOf(
    const hw::EmulatedCellConfig& config, const ScanPlan& plan,
    int samples_per_record);

}  // namespace utcell::jobs
