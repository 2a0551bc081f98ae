#include "api/routes.h"

#include "api/openapi.h"

namespace utcell::api {

std::unique_ptr<Router> BuildRouter(ApiContext& context) {
  auto router = std::make_unique<Router>();
  RegisterMetaRoutes(*router, context);
  RegisterJobRoutes(*router, context);
  return router;
}

}  // namespace utcell::api
