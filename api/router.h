#pragma once

#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "api/http.h"

namespace utcell::api {

using Handler = std::function<Response(Request&)>;

/// A query parameter of a route, for the OpenAPI document.
struct QueryParam {
  std::string name;
  std::string type;  ///< JSON Schema type: "string", "number", "integer"
  std::string description;
  bool required = false;
  /// A value the route accepts; the document's example, which contract tests
  /// send. Every query parameter has one (UndocumentedRoutes checks).
  nlohmann::json example = nullptr;
  /// The accepted values when they are a closed set (the schema's enum).
  std::vector<std::string> values = {};
};

/// What the OpenAPI document says about a route. Every route carries one, and a
/// test fails when a route lacks its summary, responses or (for bodies) its
/// request types.
struct RouteDoc {
  std::string summary;
  std::string tag;
  std::vector<QueryParam> query;
  /// Accepted request media types → JSON Schema of the body (empty = no body).
  std::vector<std::pair<std::string, nlohmann::json>> request;
  /// A POST that takes no body (e.g. cancel) says so instead of listing media
  /// types.
  bool no_request_body = false;
  /// Media type → an example body the route accepts (one per request media
  /// type; UndocumentedRoutes checks).
  std::map<std::string, nlohmann::json> request_examples = {};
  /// Status → {description, media type, JSON Schema}, and the other media
  /// types the same status may answer with (a path parameter choosing a PNG
  /// or a JSON result): each with its schema.
  struct Reply {
    int status;
    std::string description;
    std::string media_type = "application/json";
    nlohmann::json schema = nlohmann::json::object();
    std::vector<std::pair<std::string, nlohmann::json>> more_media = {};
  };
  std::vector<Reply> responses;
  /// Path parameter → example value; the parameters not named here get the
  /// document's default example for their name (see BuildOpenApi).
  std::map<std::string, nlohmann::json> path_examples = {};
  /// True for a route the server answers without a token even when it checks
  /// tokens on reads (--auth-reads): /healthz.
  bool public_route = false;
};

struct Route {
  std::string method;
  std::string pattern;  ///< "/api/v1/jobs/{id}/cancel"
  Handler handler;
  RouteDoc doc;
  std::string
      metric_name;  ///< pattern with parameters, used as a metrics label
  std::vector<std::string> segments;
};

/// Method + path pattern → handler. Patterns are literal segments and `{name}`
/// parameters that match one non-empty segment. Dispatch never throws: handler
/// exceptions go through MapException, unknown paths give 404, known paths with
/// another method give 405 with Allow.
class Router {
 public:
  void Add(std::string method, std::string pattern, RouteDoc doc,
           Handler handler);

  /// Finds the route for `request` and fills request.path_params. Returns
  /// nullptr and sets `allowed` (for a 405) when the path matches under other
  /// methods only.
  const Route* Match(Request& request, std::vector<std::string>* allowed) const;

  /// Runs the request through the matching route's handler; errors become
  /// problem+json. `route_label` gets the matched route's label (or
  /// "unmatched") for metrics.
  Response Dispatch(Request& request, std::string* route_label = nullptr) const;

  const std::vector<Route>& routes() const { return routes_; }

 private:
  std::vector<Route> routes_;
};

/// Splits "/a/b/c" into {"a", "b", "c"}.
std::vector<std::string> SplitPath(std::string_view path);

}  // namespace utcell::api
