#pragma once

#include "api/context.h"
#include "server/pipeline.h"

namespace utcell::server {

/// Mode "plan": the raster on the part's surface (the CAM step), the
/// X-axis-constraint post-processing, and the dual-robot cell (pairing, IK,
/// checks). Its results are the artifacts "trajectory.bin" (GET /trajectory)
/// and "report.json" (GET /report); a plan that fails a cell check ends
/// `failed` with the report's first violation as its error, the report still
/// stored.
class PlanPipeline : public Pipeline {
 public:
  void Run(JobContext& context) override;
};

/// Validation and estimate of a plan job: part, scan and cell blocks, limits.
api::JobMode PlanJobMode();

}  // namespace utcell::server
