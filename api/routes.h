#pragma once

#include <memory>

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// The whole route table of the server: every group of endpoints (each
/// api/*_routes.h) registered in turn. `context` must outlive the router, and
/// the router stays where it is (handlers hold references to it and to the
/// context).
std::unique_ptr<Router> BuildRouter(ApiContext& context);

}  // namespace utcell::api
