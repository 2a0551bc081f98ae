#pragma once
// A resource's endpoints as data: each route file lists {method, pattern, doc,
// handler} and its Register function hands the list to AddRoutes.

#include <functional>
#include <string>
#include <vector>

#include "api/context.h"
#include "api/http.h"
#include "api/router.h"

namespace utcell::api {

/// A handler of a route table: the server's context and the request.
using ContextHandler = std::function<Response(ApiContext&, Request&)>;

/// One row of a route table.
struct RouteEntry {
  std::string method;
  std::string pattern;  ///< "/api/v1/jobs/{id}/cancel"
  RouteDoc doc;
  ContextHandler handler;
};

/// Adds every entry of `table` to `router`, in order; each handler is called
/// with `context`, which must outlive the router.
void AddRoutes(Router& router, ApiContext& context,
               std::vector<RouteEntry> table);

}  // namespace utcell::api
