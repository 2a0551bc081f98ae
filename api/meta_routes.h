#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// GET /healthz (public), GET /metrics and GET /api/v1/openapi.json (the
/// document of the router these routes are added to).
void RegisterMetaRoutes(Router& router, ApiContext& context);

/// GET /healthz's check: a trivial query on this thread's database
/// connection. Throws (storage::Error) when the database does not answer.
void ProbeLiveness(ApiContext& context);

}  // namespace utcell::api
