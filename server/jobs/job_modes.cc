#include "server/jobs/job_modes.h"

#include "server/jobs/diagnostic_pipeline.h"
#include "server/jobs/plan_pipeline.h"
#include "server/jobs/scan_pipeline.h"
#include "server/jobs/weld_inspection_pipeline.h"

namespace utcell::jobs {

std::vector<JobMode> BuiltInJobModes(const JobModeOptions& options) {
  std::vector<JobMode> modes;
  modes.push_back({"diagnostic", DiagnosticJobMode(),
                   std::make_unique<DiagnosticPipeline>()});
  modes.push_back({"plan", PlanJobMode(), std::make_unique<PlanPipeline>()});
  modes.push_back({"through_transmission", ScanJobMode(),
                   std::make_unique<ScanPipeline>(ScanPipeline::Options{
                       .compression = options.compression,
                       .max_db_bytes = options.max_db_bytes})});
  modes.push_back({"pulse_echo_weld", api::WeldInspectionJobMode(),
                   std::make_unique<WeldInspectionPipeline>()});
  return modes;
}

}  // namespace utcell::jobs
