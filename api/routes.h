#pragma once

#include <memory>
#include <string>
#include <string_view>

#include "api/context.h"
#include "api/router.h"
#include "storage/job_repository.h"

namespace utcell::api {

/// The whole route table of the server. `context` must outlive the router, and
/// the router stays where it is (handlers hold references to it and to the
/// context).
std::unique_ptr<Router> BuildRouter(ApiContext& context);

// Each group of endpoints registers itself; BuildRouter calls them all.
void RegisterMetaRoutes(Router& router, ApiContext& context);
void RegisterJobRoutes(Router& router, ApiContext& context);

/// Serves a stored job artifact with ETag / If-None-Match (304) and
/// Cache-Control.
Response ArtifactResponse(ApiContext& context, const Request& request,
                          const std::string& job_id, const std::string& name);

/// The job `id` once it has finished: 404 when there is no such job, 409
/// (naming `results`, e.g. "its A-scans") while it is queued or running.
storage::JobRecord RequireFinishedJob(ApiContext& context,
                                      const std::string& id,
                                      std::string_view results);

}  // namespace utcell::api
