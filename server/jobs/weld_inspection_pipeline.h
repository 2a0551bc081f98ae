#pragma once

#include "api/weld_inspection.h"
#include "server/jobs/pipeline.h"

namespace utcell::jobs {

/// Mode "pulse_echo_weld" (api/weld_inspection.h, docs/weld-inspection.md):
/// planning (the DAC on the calibration block, the RRPR plan of the meander
/// with its joint limits and singularity margin), scanning (an A-scan per
/// planned point, synthesised and digitised, mapped into the views), imaging
/// (top and side views as PNG and JSON, indications, the records' poses and
/// joints). Results: artifacts "weld_<result>" of api::kWeldResults. Not
/// resumable: a job interrupted by a shutdown starts again.
class WeldInspectionPipeline : public Pipeline {
 public:
  void Run(JobContext& context) override;
};

}  // namespace utcell::jobs
