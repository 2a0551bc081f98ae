#pragma once

#include <memory>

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

}  // namespace utcell::api
