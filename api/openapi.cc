#include "api/openapi.h"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>
#include <string>

#include "api/job_spec.h"

namespace utcell::api {

const nlohmann::json& ProblemSchema() {
  static const nlohmann::json schema = {
      {"type", "object"},
      {"required", {"type", "title", "status"}},
      {"properties",
       {{"type", {{"type", "string"}}},
        {"title", {{"type", "string"}}},
        {"status", {{"type", "integer"}}},
        {"detail", {{"type", "string"}}},
        {"instance", {{"type", "string"}}},
        {"errors",
         {{"type", "array"},
          {"items",
           {{"type", "object"},
            {"properties",
             {{"pointer", {{"type", "string"}}},
              {"message", {{"type", "string"}}}}}}}}}}}};
  return schema;
}

namespace schema {
namespace {
std::string WithUnit(const std::string& description, const std::string& unit) {
  if (unit.empty()) return description;
  return description + " (" + unit + ")";
}
void AddBounds(nlohmann::json& out, const Bounds& b) {
  if (b.min) out["minimum"] = *b.min;
  if (b.max) out["maximum"] = *b.max;
  if (b.exclusive_min) out["exclusiveMinimum"] = *b.exclusive_min;
}
}  // namespace

nlohmann::json Number(const std::string& description, const std::string& unit,
                      const Bounds& bounds) {
  nlohmann::json out = {{"type", "number"},
                        {"description", WithUnit(description, unit)}};
  if (!unit.empty()) out["x-unit"] = unit;
  AddBounds(out, bounds);
  return out;
}

nlohmann::json Integer(const std::string& description, const Bounds& bounds) {
  nlohmann::json out = {{"type", "integer"}, {"description", description}};
  AddBounds(out, bounds);
  return out;
}

nlohmann::json String(const std::string& description) {
  return {{"type", "string"}, {"description", description}};
}

nlohmann::json Boolean(const std::string& description) {
  return {{"type", "boolean"}, {"description", description}};
}

nlohmann::json Enum(const std::string& description,
                    const std::vector<std::string>& values) {
  return {{"type", "string"}, {"description", description}, {"enum", values}};
}

nlohmann::json Array(const nlohmann::json& items,
                     const std::string& description, size_t size) {
  nlohmann::json out = {{"type", "array"}, {"items", items}};
  if (!description.empty()) out["description"] = description;
  if (items.contains("x-unit")) out["x-unit"] = items["x-unit"];
  if (size > 0) {
    out["minItems"] = size;
    out["maxItems"] = size;
  }
  return out;
}

nlohmann::json Vector(size_t size, const std::string& description,
                      const std::string& unit) {
  nlohmann::json out =
      Array({{"type", "number"}}, WithUnit(description, unit), size);
  if (!unit.empty()) out["x-unit"] = unit;
  return out;
}

nlohmann::json Object(const nlohmann::json& properties,
                      const std::vector<std::string>& required,
                      const std::string& description) {
  nlohmann::json out = {{"type", "object"}, {"properties", properties}};
  if (!required.empty()) out["required"] = required;
  if (!description.empty()) out["description"] = description;
  return out;
}

nlohmann::json Ref(const std::string& name) {
  return {{"$ref", "#/components/schemas/" + name}};
}

nlohmann::json Pose(const std::string& description) {
  return Object(
      {{"position_mm", Vector(3, "Position [x, y, z]", "mm")},
       {"euler_xyz_deg",
        Vector(3, "X-Y-Z Euler angles [α, β, γ] (seed 000 Eq. 15)", "deg")}},
      {"position_mm", "euler_xyz_deg"}, description);
}

nlohmann::json Nullable(nlohmann::json of) {
  if (of.contains("type") && of["type"].is_string()) {
    of["type"] = {of["type"], "null"};
    return of;
  }
  return {{"oneOf", {std::move(of), {{"type", "null"}}}}};
}

}  // namespace schema

namespace {
std::string Lower(std::string s) {
  for (char& c : s)
    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::vector<std::string> PathParams(const std::string& pattern) {
  std::vector<std::string> out;
  for (const auto& seg : SplitPath(pattern)) {
    if (seg.size() > 2 && seg.front() == '{' && seg.back() == '}') {
      out.push_back(seg.substr(1, seg.size() - 2));
    }
  }
  return out;
}

/// "get" + the pattern's segments after /api/v1 in camel case, a parameter as
/// "By" + its name: GET /api/v1/jobs/{id}/cscan.png → getJobsByIdCscanPng.
std::string OperationId(const Route& route) {
  std::string id = Lower(route.method);
  std::vector<std::string> segments = SplitPath(route.pattern);
  size_t first = 0;
  if (segments.size() >= 2 && segments[0] == "api" && segments[1] == "v1") {
    first = 2;
  }
  for (size_t i = first; i < segments.size(); ++i) {
    std::string seg = segments[i];
    if (seg.size() > 2 && seg.front() == '{' && seg.back() == '}') {
      seg = "by_" + seg.substr(1, seg.size() - 2);
    }
    bool upper = true;
    for (char c : seg) {
      if (!std::isalnum(static_cast<unsigned char>(c))) {
        upper = true;
        continue;
      }
      id += upper
                ? static_cast<char>(std::toupper(static_cast<unsigned char>(c)))
                : c;
      upper = false;
    }
  }
  return id;
}

/// The example of a path parameter the route does not name: an id in the
/// form the server makes them (storage::NewId), record index 0.
nlohmann::json DefaultPathExample(const std::string& name) {
  if (name == "index") return 0;
  return "0123456789abcdef";
}

nlohmann::json PathParamSchema(const std::string& name) {
  if (name == "index") {
    return {{"type", "integer"}, {"minimum", 0}};
  }
  return {{"type", "string"}, {"minLength", 1}};
}

nlohmann::json ProblemReply(const std::string& description) {
  return {{"description", description},
          {"content",
           {{"application/problem+json",
             {{"schema", {{"$ref", "#/components/schemas/Problem"}}}}}}}};
}

/// The error answers every route of a kind gives, which a route's own doc
/// need not list: what the server (token check, target parsing), the router
/// (unknown query parameters) and the shared body and id helpers answer.
void AddCommonErrors(const Route& route, bool secured, nlohmann::json& out) {
  auto add = [&out](int status, const std::string& description) {
    std::string key = std::to_string(status);
    if (!out.contains(key)) out[key] = ProblemReply(description);
  };
  const bool body = !route.doc.request.empty();
  add(400, body ? "Malformed request: the request target, or a body that is "
                  "not what its media type says"
                : "Malformed request target");
  if (secured) {
    add(401,
        "No valid 'Authorization: Bearer TOKEN' header (the server was "
        "started with --token; reads need it with --auth-reads)");
  }
  if (!PathParams(route.pattern).empty()) {
    add(404, "No resource with that id");
  }
  if (body) {
    add(413, "The body exceeds the server's request size limit");
    add(415, "The body's media type is not one the route accepts");
  }
  if (route.method == "GET" || body || !route.doc.query.empty()) {
    add(422,
        route.method == "GET"
            ? "A query parameter that the route does not take or that is "
              "out of range"
            : "Valid syntax that fails validation; errors[] points at each "
              "problem");
  }
}

nlohmann::json QueryParamJson(const QueryParam& q) {
  nlohmann::json schema = {{"type", q.type}};
  if (!q.values.empty()) schema["enum"] = q.values;
  nlohmann::json p = {{"name", q.name},
                      {"in", "query"},
                      {"required", q.required},
                      {"description", q.description},
                      {"schema", schema}};
  if (!q.example.is_null()) p["example"] = q.example;
  return p;
}

nlohmann::json Operation(const Route& route) {
  const RouteDoc& doc = route.doc;
  nlohmann::json op;
  op["summary"] = doc.summary;
  if (!doc.tag.empty()) op["tags"] = {doc.tag};
  op["operationId"] = OperationId(route);
  // The server checks tokens only when started with --token: writes then
  // always need one, reads only with --auth-reads ({} = without a token).
  const bool secured = !doc.public_route;
  const nlohmann::json anonymous = nlohmann::json::object();
  const nlohmann::json bearer = {{"bearerAuth", nlohmann::json::array()}};
  if (!secured) {
    op["security"] = nlohmann::json::array({anonymous});
  } else if (route.method == "GET") {
    op["security"] = nlohmann::json::array({anonymous, bearer});
  } else {
    op["security"] = nlohmann::json::array({bearer});
  }
  nlohmann::json params = nlohmann::json::array();
  for (const auto& name : PathParams(route.pattern)) {
    auto it = doc.path_examples.find(name);
    params.push_back({{"name", name},
                      {"in", "path"},
                      {"required", true},
                      {"schema", PathParamSchema(name)},
                      {"example", it != doc.path_examples.end()
                                      ? it->second
                                      : DefaultPathExample(name)}});
  }
  for (const auto& q : doc.query) params.push_back(QueryParamJson(q));
  if (!params.empty()) op["parameters"] = params;
  if (!doc.request.empty()) {
    nlohmann::json content = nlohmann::json::object();
    for (const auto& [media, schema] : doc.request) {
      content[media] = {{"schema", schema}};
      if (auto it = doc.request_examples.find(media);
          it != doc.request_examples.end()) {
        content[media]["example"] = it->second;
      }
    }
    op["requestBody"] = {{"required", true}, {"content", content}};
  }
  nlohmann::json responses = nlohmann::json::object();
  for (const auto& reply : doc.responses) {
    nlohmann::json r = {{"description", reply.description}};
    if (reply.media_type == "application/problem+json") {
      r = ProblemReply(reply.description);
    } else if (!reply.media_type.empty()) {
      r["content"] = {{reply.media_type, {{"schema", reply.schema}}}};
      for (const auto& [media, schema] : reply.more_media) {
        r["content"][media] = {{"schema", schema}};
      }
    }
    responses[std::to_string(reply.status)] = r;
  }
  AddCommonErrors(route, secured, responses);
  responses["default"] = ProblemReply("An error, as RFC 9457 problem+json");
  op["responses"] = responses;
  return op;
}
}  // namespace

nlohmann::json BuildOpenApi(const Router& router) {
  nlohmann::json paths = nlohmann::json::object();
  for (const Route& route : router.routes()) {
    paths[route.pattern][Lower(route.method)] = Operation(route);
  }
  nlohmann::json schemas = JobSpecSchemas();
  schemas["Problem"] = ProblemSchema();
  return {{"openapi", "3.1.0"},
          {"info",
           {{"title", "utcell"},
            {"version", "1.0.0"},
            {"description",
             "Robotic ultrasonic inspection server: parts, scan jobs, "
             "trajectories, A-scans and C-scans. Units are carried in field "
             "names (_mm, _deg, _s, _us, _mhz, _db, ...) and repeated in each "
             "field's description."},
            {"license",
             {{"name", "Proprietary: all rights reserved"},
              {"identifier", "LicenseRef-utcell-proprietary"}}}}},
          {"servers",
           {{{"url", "/"},
             {"description", "The server that serves this document"}}}},
          {"paths", paths},
          {"components",
           {{"schemas", schemas},
            {"securitySchemes",
             {{"bearerAuth",
               {{"type", "http"},
                {"scheme", "bearer"},
                {"description",
                 "A token given to the server with --token TOKEN, sent as "
                 "'Authorization: Bearer TOKEN'. Without --token the server "
                 "checks none (and binds to loopback only)."}}}}}}}};
}

std::vector<std::string> UndocumentedRoutes(const Router& router) {
  std::vector<std::string> problems;
  for (const Route& route : router.routes()) {
    std::string name = route.method + " " + route.pattern;
    if (route.doc.summary.empty()) problems.push_back(name + ": no summary");
    bool success = false;
    for (const auto& r : route.doc.responses) {
      success = success || (r.status >= 200 && r.status < 300);
      if (r.description.empty()) {
        problems.push_back(name + ": response " + std::to_string(r.status) +
                           " has no description");
      }
      std::set<std::string> media = {r.media_type};
      for (const auto& [type, unused] : r.more_media) {
        if (type.empty() || !media.insert(type).second) {
          problems.push_back(name + ": response " + std::to_string(r.status) +
                             " lists media type '" + type + "' twice");
        }
      }
    }
    if (!success) problems.push_back(name + ": no documented success response");
    if ((route.method == "POST" || route.method == "PUT") &&
        route.doc.request.empty() && !route.doc.no_request_body) {
      problems.push_back(name + ": no request body media type");
    }
    for (const auto& q : route.doc.query) {
      if (q.example.is_null()) {
        problems.push_back(name + ": query parameter " + q.name +
                           " has no example");
      }
    }
    for (const auto& [media, unused] : route.doc.request) {
      if (!route.doc.request_examples.contains(media)) {
        problems.push_back(name + ": request body " + media +
                           " has no example");
      }
    }
    for (const auto& [param, unused] : route.doc.path_examples) {
      const auto params = PathParams(route.pattern);
      if (std::find(params.begin(), params.end(), param) == params.end()) {
        problems.push_back(name + ": example of " + param +
                           ", which is not a path parameter");
      }
    }
  }
  return problems;
}

}  // namespace utcell::api
