#pragma once

// The parts resource over HTTP (shared/API.md "Parts"): create from JSON or an
// STL upload, fetch, list, delete.

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// Adds POST/GET /api/v1/parts and GET/DELETE /api/v1/parts/{id}. `context`
/// must outlive the router.
void RegisterPartRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
