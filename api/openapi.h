#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "api/router.h"

namespace utcell::api {

/// The OpenAPI 3.1 document of every route in `router`, from the routes'
/// RouteDoc.
nlohmann::json BuildOpenApi(const Router& router);

/// Problems with the documentation of routes: a route without a summary,
/// without a documented success response, a POST/PUT without a request media
/// type, a query parameter or request media type without an example, a path
/// example of a parameter not named in the pattern. Empty when all routes are
/// documented.
std::vector<std::string> UndocumentedRoutes(const Router& router);

/// The JSON Schema of an RFC 9457 problem object, shared by the documents of
/// all routes.
const nlohmann::json& ProblemSchema();

/// Small builders of JSON Schemas for the route documents. A quantity carries
/// its unit twice: in its description ("(mm)") and as "x-unit".
namespace schema {

/// Bounds of a number; all optional.
struct Bounds {
  std::optional<double> min;
  std::optional<double> max;
  std::optional<double> exclusive_min;
};

/// A number in `unit` ("" = a plain ratio or count).
nlohmann::json Number(const std::string& description,
                      const std::string& unit = "", const Bounds& bounds = {});
/// A whole number.
nlohmann::json Integer(const std::string& description,
                       const Bounds& bounds = {});
/// A string.
nlohmann::json String(const std::string& description);
/// A boolean.
nlohmann::json Boolean(const std::string& description);
/// A string out of `values`.
nlohmann::json Enum(const std::string& description,
                    const std::vector<std::string>& values);
/// An array of `items`; `size` > 0 fixes its length.
nlohmann::json Array(const nlohmann::json& items,
                     const std::string& description = "", size_t size = 0);
/// `size` numbers in `unit`, e.g. a position [x, y, z] in mm.
nlohmann::json Vector(size_t size, const std::string& description,
                      const std::string& unit);
/// An object with `properties`; `required` must name some of them.
nlohmann::json Object(const nlohmann::json& properties,
                      const std::vector<std::string>& required = {},
                      const std::string& description = "");
/// A reference to components.schemas.NAME.
nlohmann::json Ref(const std::string& name);
/// A pose P: {"position_mm": [x, y, z], "euler_xyz_deg": [α, β, γ]}.
nlohmann::json Pose(const std::string& description);
/// `of` or null.
nlohmann::json Nullable(nlohmann::json of);

}  // namespace schema

}  // namespace utcell::api
