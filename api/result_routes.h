#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// Results of plan and scan jobs: GET /api/v1/jobs/{id}/trajectory (JSON or
/// CSV, per robot), /report (the feasibility report) and /joints.png (the joint
/// curves of seed 000 Fig. 9 and 11). 404 for an unknown job, 409 while the job
/// has not completed (or when it failed before the result existed).
void RegisterResultRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
