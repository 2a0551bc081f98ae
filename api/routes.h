#pragma once

#include <memory>
#include <string>

#include "api/context.h"
#include "api/router.h"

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

}  // namespace utcell::api
