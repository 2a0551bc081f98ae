#pragma once

#include <nlohmann/json.hpp>

#include "api/router.h"

namespace utcell::api {

/// The OpenAPI 3.1 document of every route in `router`, from the routes'
/// RouteDoc.
nlohmann::json BuildOpenApi(const Router& router);

/// Problems with the documentation of routes: a route without a summary,
/// without a documented success response, a POST/PUT without a request media
/// type, a path parameter not named in the pattern. Empty when all routes are
/// documented.
std::vector<std::string> UndocumentedRoutes(const Router& router);

/// The JSON Schema of an RFC 9457 problem object, shared by the documents of
/// all routes.
const nlohmann::json& ProblemSchema();

}  // namespace utcell::api
