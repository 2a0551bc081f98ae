#include "server/jobs/job_modes.h"

#include "server/jobs/diagnostic_pipeline.h"
#include "server/jobs/estimates.h"
#include "server/jobs/plan_pipeline.h"
#include "server/jobs/scan_pipeline.h"
#include "server/jobs/weld_inspection_pipeline.h"

namespace utcell::jobs {
namespace {

/// The weld inspection's submission (api::WeldInspectionJobMode) with its
/// stored A-scans checked against the disk and the quota (507), as a scan's.
api::JobMode WeldJobMode() {
  api::JobMode mode = api::WeldInspectionJobMode();
  mode.admit = [admit = mode.admit](api::Validator& v,
                                    const nlohmann::json& request,
                                    const api::ApiContext& context) {
    api::JobAdmission admission = admit(v, request, context);
    if (v.ok() && admission.estimate.contains("disk_bytes")) {
      ScanStorageEstimate bytes;
      bytes.disk = admission.estimate["disk_bytes"].get<std::uint64_t>();
      CheckScanStorage(context.database(), context.limits.max_db_bytes, bytes,
                       admission.estimate);
    }
    return admission;
  };
  return mode;
}

}  // namespace

std::vector<JobMode> BuiltInJobModes(const JobModeOptions& options) {
  std::vector<JobMode> modes;
  modes.push_back({"diagnostic", DiagnosticJobMode(),
                   std::make_unique<DiagnosticPipeline>()});
  modes.push_back({"plan", PlanJobMode(), std::make_unique<PlanPipeline>()});
  modes.push_back({"through_transmission", ScanJobMode(),
                   std::make_unique<ScanPipeline>(ScanPipeline::Options{
                       .compression = options.compression,
                       .max_db_bytes = options.max_db_bytes})});
  modes.push_back(
      {"pulse_echo_weld", WeldJobMode(),
       std::make_unique<WeldInspectionPipeline>(WeldInspectionPipeline::Options{
           .compression = options.compression,
           .max_db_bytes = options.max_db_bytes})});
  return modes;
}

}  // namespace utcell::jobs
