#pragma once

#include <cstdint>

#include "api/weld_inspection.h"
#include "server/jobs/pipeline.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {

/// Mode "pulse_echo_weld" (api/weld_inspection.h, docs/weld-inspection.md):
/// planning (the DAC on the calibration block, the RRPR plan of the meander
/// with its joint limits and singularity margin), scanning (an A-scan per
/// planned point, synthesised and digitised, mapped into the views), imaging
/// (top and side views as PNG and JSON, indications, the records' poses and
/// joints). Results: artifacts "weld_<result>" of api::kWeldResults, and the
/// A-scans in the job's scan (server/jobs/weld_ascan_store.h), stored as they
/// are synthesised. Not resumable: a job interrupted by a shutdown starts
/// again.
class WeldInspectionPipeline : public Pipeline {
 public:
  struct Options {
    /// How the A-scans are stored (--scan-compression).
    storage::SampleCompression compression = storage::SampleCompression::kNone;
    /// --max-db-bytes (0: none): caps the job's scan file.
    std::uint64_t max_db_bytes = 0;
  };
  WeldInspectionPipeline() = default;
  explicit WeldInspectionPipeline(Options options) : options_(options) {}
  void Run(JobContext& context) override;

 private:
  Options options_;
};

}  // namespace utcell::jobs
