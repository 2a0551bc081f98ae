#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// The job queue: POST /api/v1/jobs (validated and sized first), GET
/// /api/v1/jobs (a page, newest first), GET and DELETE /api/v1/jobs/{id},
/// /events (Server-Sent Events), /cancel and /artifacts/{name}.
void RegisterJobRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
