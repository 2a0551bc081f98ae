#include "api/route_table.h"

#include <utility>

namespace utcell::api {

void AddRoutes(Router& router, ApiContext& context,
               std::vector<RouteEntry> table) {
  for (RouteEntry& entry : table) {
    router.Add(
        std::move(entry.method), std::move(entry.pattern), std::move(entry.doc),
        [&context, handler = std::move(entry.handler)](Request& request) {
          return handler(context, request);
        });
  }
}

}  // namespace utcell::api
