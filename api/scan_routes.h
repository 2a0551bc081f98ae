#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// The stored A-scans of a scan job: GET /api/v1/jobs/{id}/ascans/{index} and
/// GET /api/v1/jobs/{id}/ascans?u_mm=&v_mm= (the record nearest to (u, v)).
/// 404 for an unknown job or record, 409 while the job is still running
/// (a cancelled or failed job serves the records it stored).
void RegisterScanRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
