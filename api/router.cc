#include "api/router.h"

#include <algorithm>

#include "api/problem.h"
#include "api/validate.h"

namespace utcell::api {

std::vector<std::string> SplitPath(std::string_view path) {
  // Empty segments are kept ("/a//b/" is a, "", b, ""): a path that differs
  // from a route only by extra slashes is not that route.
  std::vector<std::string> out;
  if (path.empty() || path == "/") return out;
  size_t i = path.front() == '/' ? 1 : 0;
  while (true) {
    size_t j = path.find('/', i);
    if (j == std::string_view::npos) {
      out.emplace_back(path.substr(i));
      return out;
    }
    out.emplace_back(path.substr(i, j - i));
    i = j + 1;
  }
}

void Router::Add(std::string method, std::string pattern, RouteDoc doc,
                 Handler handler) {
  Route route;
  route.segments = SplitPath(pattern);
  route.metric_name = pattern;
  route.method = std::move(method);
  route.pattern = std::move(pattern);
  route.handler = std::move(handler);
  route.doc = std::move(doc);
  routes_.push_back(std::move(route));
}

namespace {
bool IsParam(const std::string& s) {
  return s.size() > 2 && s.front() == '{' && s.back() == '}';
}

bool MatchSegments(const Route& route, const std::vector<std::string>& parts,
                   std::map<std::string, std::string>* params) {
  if (route.segments.size() != parts.size()) return false;
  for (size_t i = 0; i < parts.size(); ++i) {
    const std::string& seg = route.segments[i];
    if (IsParam(seg)) {
      if (parts[i].empty()) return false;
      if (params) (*params)[seg.substr(1, seg.size() - 2)] = parts[i];
    } else if (seg != parts[i]) {
      return false;
    }
  }
  return true;
}
}  // namespace

const Route* Router::Match(Request& request,
                           std::vector<std::string>* allowed) const {
  std::vector<std::string> parts = SplitPath(request.path);
  // A literal segment beats a parameter: "/jobs/{id}" must not swallow a
  // literal route of the same length, so literal-only matches are tried first.
  const Route* best = nullptr;
  int best_params = 1 << 30;
  for (const Route& route : routes_) {
    if (route.method != request.method &&
        !(request.method == "HEAD" && route.method == "GET")) {
      continue;
    }
    if (!MatchSegments(route, parts, nullptr)) continue;
    int params = static_cast<int>(
        std::count_if(route.segments.begin(), route.segments.end(), IsParam));
    if (params < best_params) {
      best = &route;
      best_params = params;
    }
  }
  if (best) {
    request.path_params.clear();
    MatchSegments(*best, parts, &request.path_params);
    return best;
  }
  if (allowed) {
    allowed->clear();
    for (const Route& route : routes_) {
      if (MatchSegments(route, parts, nullptr) &&
          std::find(allowed->begin(), allowed->end(), route.method) ==
              allowed->end()) {
        allowed->push_back(route.method);
        if (route.method == "GET") allowed->push_back("HEAD");
      }
    }
  }
  return nullptr;
}

Response Router::Dispatch(Request& request, std::string* route_label) const {
  std::vector<std::string> allowed;
  const Route* route = Match(request, &allowed);
  if (!route) {
    if (route_label) *route_label = "unmatched";
    if (!allowed.empty()) {
      std::string allow;
      for (const auto& m : allowed) allow += (allow.empty() ? "" : ", ") + m;
      ApiError e(405, "Method Not Allowed",
                 "method " + request.method + " is not allowed on " +
                     request.path + "; allowed: " + allow);
      e.WithHeader("Allow", allow);
      return ProblemResponse(e, request.path);
    }
    return ProblemResponse(404, "no resource at " + request.path, request.path);
  }
  if (route_label) *route_label = route->metric_name;
  try {
    // A read takes exactly the parameters its OpenAPI entry lists (none for
    // most): a misspelt one is refused instead of silently ignored.
    if (route->method == "GET" && !request.query.empty()) {
      std::vector<std::string> known;
      std::string list;
      for (const QueryParam& q : route->doc.query) {
        known.push_back(q.name);
        list += (list.empty() ? "" : ", ") + q.name;
      }
      RejectQuery(request, known,
                  "is not a parameter of GET " + route->pattern +
                      (list.empty() ? " (it takes none)" : " (" + list + ")"));
    }
    return route->handler(request);
  } catch (...) {
    return MapException(std::current_exception(), request.path);
  }
}

}  // namespace utcell::api
