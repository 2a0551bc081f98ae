#include "api/openapi.h"

#include <cctype>
#include <map>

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
}  // namespace

nlohmann::json BuildOpenApi(const Router& router) {
  nlohmann::json paths = nlohmann::json::object();
  for (const Route& route : router.routes()) {
    nlohmann::json op;
    op["summary"] = route.doc.summary;
    if (!route.doc.tag.empty()) op["tags"] = {route.doc.tag};
    op["operationId"] = Lower(route.method) + route.pattern;
    nlohmann::json params = nlohmann::json::array();
    for (const auto& name : PathParams(route.pattern)) {
      params.push_back({{"name", name},
                        {"in", "path"},
                        {"required", true},
                        {"schema", {{"type", "string"}}}});
    }
    for (const auto& q : route.doc.query) {
      params.push_back({{"name", q.name},
                        {"in", "query"},
                        {"required", q.required},
                        {"description", q.description},
                        {"schema", {{"type", q.type}}}});
    }
    if (!params.empty()) op["parameters"] = params;
    if (!route.doc.request.empty()) {
      nlohmann::json content = nlohmann::json::object();
      for (const auto& [media, schema] : route.doc.request) {
        content[media] = {{"schema", schema}};
      }
      op["requestBody"] = {{"required", true}, {"content", content}};
    }
    nlohmann::json responses = nlohmann::json::object();
    for (const auto& reply : route.doc.responses) {
      nlohmann::json r = {{"description", reply.description}};
      if (!reply.media_type.empty()) {
        r["content"] = {{reply.media_type, {{"schema", reply.schema}}}};
      }
      responses[std::to_string(reply.status)] = r;
    }
    responses["default"] = {
        {"description", "An error, as RFC 9457 problem+json"},
        {"content",
         {{"application/problem+json",
           {{"schema", {{"$ref", "#/components/schemas/Problem"}}}}}}}};
    op["responses"] = responses;
    paths[route.pattern][Lower(route.method)] = op;
  }
  return {{"openapi", "3.1.0"},
          {"info",
           {{"title", "utcell"},
            {"version", "1.0.0"},
            {"description",
             "Robotic ultrasonic inspection server: parts, scan jobs, "
             "trajectories, "
             "A-scans and C-scans. Units are carried in field names."}}},
          {"servers", {{{"url", "/"}}}},
          {"paths", paths},
          {"components", {{"schemas", {{"Problem", ProblemSchema()}}}}}};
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
    }
    if (!success) problems.push_back(name + ": no documented success response");
    if ((route.method == "POST" || route.method == "PUT") &&
        route.doc.request.empty() && !route.doc.no_request_body) {
      problems.push_back(name + ": no request body media type");
    }
  }
  return problems;
}

}  // namespace utcell::api
