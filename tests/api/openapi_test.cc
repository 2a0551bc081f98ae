#include "api/openapi.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <functional>
#include <regex>
#include <set>
#include <string>

#include "api/job_spec.h"
#include "api_test_support.h"

namespace utcell::api {
namespace {

TEST(OpenApi, EveryRouteOfTheServerIsDocumented) {
  testing::TestApi api;
  auto problems = UndocumentedRoutes(*api.router);
  EXPECT_TRUE(problems.empty()) << ::testing::PrintToString(problems);
  nlohmann::json doc = BuildOpenApi(*api.router);
  EXPECT_EQ(doc["openapi"], "3.1.0");
  for (const Route& route : api.router->routes()) {
    std::string method = route.method;
    for (char& c : method) c = static_cast<char>(std::tolower(c));
    EXPECT_TRUE(doc["paths"].contains(route.pattern)) << route.pattern;
    EXPECT_TRUE(doc["paths"][route.pattern].contains(method))
        << route.method << " " << route.pattern;
  }
}

TEST(OpenApi, DetectsAnUndocumentedRoute) {
  Router router;
  router.Add("POST", "/x", {}, [](Request&) { return Response{}; });
  auto problems = UndocumentedRoutes(router);
  ASSERT_EQ(problems.size(), 3u);  // summary, success response, request body
  EXPECT_NE(problems[0].find("POST /x"), std::string::npos);
}

TEST(OpenApi, PathParametersAndProblemComponent) {
  Router router;
  router.Add("GET", "/jobs/{id}", {.summary = "s", .responses = {{200, "ok"}}},
             [](Request&) { return Response{}; });
  auto doc = BuildOpenApi(router);
  auto params = doc["paths"]["/jobs/{id}"]["get"]["parameters"];
  ASSERT_EQ(params.size(), 1u);
  EXPECT_EQ(params[0]["name"], "id");
  EXPECT_EQ(params[0]["in"], "path");
  EXPECT_TRUE(doc["components"]["schemas"].contains("Problem"));
}

TEST(OpenApi, ServedDocumentIsTheRouterDocument) {
  testing::TestApi api;
  auto r = api.Call("GET", "/api/v1/openapi.json");
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(testing::Body(r), BuildOpenApi(*api.router));
}

// Calls `f(operation, method, path)` for every operation of `doc`.
void ForEachOperation(
    const nlohmann::json& doc,
    const std::function<void(const nlohmann::json&, const std::string&,
                             const std::string&)>& f) {
  for (const auto& [path, ops] : doc["paths"].items()) {
    for (const auto& [method, op] : ops.items()) f(op, method, path);
  }
}

// Calls `f(schema, where)` for every schema object below `node`.
void ForEachSchema(
    const nlohmann::json& node, const std::string& where,
    const std::function<void(const nlohmann::json&, const std::string&)>& f) {
  if (node.is_array()) {
    for (size_t i = 0; i < node.size(); ++i) {
      ForEachSchema(node[i], where + "/" + std::to_string(i), f);
    }
    return;
  }
  if (!node.is_object()) return;
  if (node.contains("type") || node.contains("properties")) f(node, where);
  for (const auto& [key, value] : node.items()) {
    if (key == "example" || key == "examples") continue;  // data, not schema
    ForEachSchema(value, where + "/" + key, f);
  }
}

TEST(OpenApi, BearerSecurityOnWhatNeedsIt) {
  testing::TestApi api;
  const nlohmann::json doc = BuildOpenApi(*api.router);
  const auto& scheme = doc["components"]["securitySchemes"]["bearerAuth"];
  EXPECT_EQ(scheme["type"], "http");
  EXPECT_EQ(scheme["scheme"], "bearer");
  const nlohmann::json bearer = {{"bearerAuth", nlohmann::json::array()}};
  const nlohmann::json anonymous = nlohmann::json::object();
  ForEachOperation(doc, [&](const nlohmann::json& op, const std::string& method,
                            const std::string& path) {
    const std::string name = method + " " + path;
    ASSERT_TRUE(op.contains("security")) << name;
    const auto& security = op["security"];
    // The viewer's files (tag "viewer") are public like /healthz.
    const auto& tags = op.value("tags", nlohmann::json::array());
    const bool viewer_file =
        std::find(tags.begin(), tags.end(), "viewer") != tags.end();
    if (path == "/healthz" || viewer_file) {
      // The server never asks for a token there (HttpServer::Authorized):
      // liveness, and the viewer's files, which must load to ask for it.
      EXPECT_EQ(security, nlohmann::json::array({anonymous})) << name;
      EXPECT_FALSE(op["responses"].contains("401")) << name;
    } else if (method == "get") {
      // Reads need it only with --auth-reads.
      EXPECT_EQ(security, nlohmann::json::array({anonymous, bearer})) << name;
      EXPECT_TRUE(op["responses"].contains("401")) << name;
    } else {
      EXPECT_EQ(security, nlohmann::json::array({bearer})) << name;
      EXPECT_TRUE(op["responses"].contains("401")) << name;
    }
  });
}

TEST(OpenApi, OperationIdsAreUniqueAndUrlSafe) {
  testing::TestApi api;
  const nlohmann::json doc = BuildOpenApi(*api.router);
  std::set<std::string> seen;
  const std::regex url_safe("[a-z]+[A-Za-z0-9]*");
  ForEachOperation(doc, [&](const nlohmann::json& op, const std::string& method,
                            const std::string& path) {
    ASSERT_TRUE(op.contains("operationId")) << method << " " << path;
    const std::string id = op["operationId"];
    EXPECT_TRUE(std::regex_match(id, url_safe)) << id;
    EXPECT_TRUE(seen.insert(id).second) << "operationId " << id << " twice";
  });
  EXPECT_EQ(doc["paths"]["/api/v1/jobs/{id}/cscan.png"]["get"]["operationId"],
            "getJobsByIdCscanPng");
  EXPECT_EQ(
      doc["paths"]["/api/v1/jobs/{id}/ascans/{index}"]["get"]["operationId"],
      "getJobsByIdAscansByIndex");
  EXPECT_EQ(doc["paths"]["/healthz"]["get"]["operationId"], "getHealthz");
}

TEST(OpenApi, EveryOperationHasAClientErrorAnswer) {
  testing::TestApi api;
  const nlohmann::json doc = BuildOpenApi(*api.router);
  ForEachOperation(doc, [&](const nlohmann::json& op, const std::string& method,
                            const std::string& path) {
    bool client_error = false;
    for (const auto& [status, reply] : op["responses"].items()) {
      client_error = client_error || (status.size() == 3 && status[0] == '4');
    }
    EXPECT_TRUE(client_error) << method << " " << path;
    // An id that names nothing is a 404; a query or body that fails
    // validation a 422.
    if (path.find('{') != std::string::npos) {
      EXPECT_TRUE(op["responses"].contains("404")) << method << " " << path;
    }
    if (op.contains("requestBody") || method == "get") {
      EXPECT_TRUE(op["responses"].contains("422")) << method << " " << path;
    }
  });
}

TEST(OpenApi, EveryParameterAndBodyHasAnExampleItsSchemaAccepts) {
  testing::TestApi api;
  const nlohmann::json doc = BuildOpenApi(*api.router);
  ForEachOperation(doc, [&](const nlohmann::json& op, const std::string& method,
                            const std::string& path) {
    const std::string name = method + " " + path;
    for (const auto& p : op.value("parameters", nlohmann::json::array())) {
      ASSERT_TRUE(p.contains("example")) << name << " " << p["name"];
      const auto& example = p["example"];
      const std::string type = p["schema"]["type"];
      if (type == "string") {
        EXPECT_TRUE(example.is_string()) << name;
      } else if (type == "number") {
        EXPECT_TRUE(example.is_number()) << name;
      } else if (type == "integer") {
        EXPECT_TRUE(example.is_number_integer()) << name;
      }
      if (p["schema"].contains("enum")) {
        const auto& values = p["schema"]["enum"];
        EXPECT_NE(std::find(values.begin(), values.end(), example),
                  values.end())
            << name << " " << p["name"];
      }
    }
    if (op.contains("requestBody")) {
      for (const auto& [media, content] :
           op["requestBody"]["content"].items()) {
        EXPECT_TRUE(content.contains("example")) << name << " " << media;
      }
    }
  });
  // The job example names the blocks the job request refers to.
  const auto& job = doc["paths"]["/api/v1/jobs"]["post"]["requestBody"]
                       ["content"]["application/json"];
  for (const std::string block : {"scan", "cell", "ultrasound", "emulation"}) {
    EXPECT_TRUE(job["example"].contains(block)) << block;
  }
}

TEST(OpenApi, SchemasDefineWhatTheyRequireAndCarryTheirUnits) {
  testing::TestApi api;
  const nlohmann::json doc = BuildOpenApi(*api.router);
  EXPECT_TRUE(doc["info"]["license"].contains("name"));
  const std::regex with_unit(".*_(mm|deg|rad|s|us|mhz|hz|db|mm_per_s|mm2)");
  ForEachSchema(doc, "", [&](const nlohmann::json& s, const std::string& at) {
    if (s.value("type", nlohmann::json()) == "object") {
      // No bare {"type": "object"}: its members are spelled out.
      EXPECT_TRUE(s.contains("properties") ||
                  s.contains("additionalProperties"))
          << at;
    }
    const auto properties = s.value("properties", nlohmann::json::object());
    for (const auto& r : s.value("required", nlohmann::json::array())) {
      EXPECT_TRUE(properties.contains(r)) << at << ": " << r;
    }
    for (const auto& [name, p] : properties.items()) {
      const auto type = p.value("type", nlohmann::json());
      const bool number = type == "number" || type == "array" ||
                          type == nlohmann::json({"number", "null"});
      if (number && std::regex_match(name, with_unit)) {
        EXPECT_TRUE(p.contains("x-unit")) << at << "/" << name;
      }
    }
  });
}

TEST(OpenApi, JobRequestBlocksReferToTheJobSpecSchemas) {
  testing::TestApi api;
  const nlohmann::json doc = BuildOpenApi(*api.router);
  const auto& properties =
      doc["paths"]["/api/v1/jobs"]["post"]["requestBody"]["content"]
         ["application/json"]["schema"]["properties"];
  const std::vector<std::pair<std::string, std::string>> blocks = {
      {"scan", "ScanSpec"},
      {"cell", "CellSpec"},
      {"ultrasound", "UltrasoundSpec"},
      {"emulation", "EmulationSpec"},
      {"imaging", "ImagingSpec"}};
  for (const auto& [block, name] : blocks) {
    EXPECT_EQ(properties[block]["$ref"], "#/components/schemas/" + name);
    EXPECT_TRUE(doc["components"]["schemas"].contains(name)) << name;
    EXPECT_TRUE(JobSpecSchemas().contains(name)) << name;
  }
  EXPECT_TRUE(properties.contains("mode"));
  EXPECT_TRUE(properties.contains("part_id"));
}

TEST(OpenApi, DetectsAQueryParameterOrBodyWithoutExample) {
  Router router;
  router.Add("POST", "/x",
             {.summary = "s",
              .query = {{"q", "string", "a parameter"}},
              .request = {{"application/json", {{"type", "object"}}}},
              .responses = {{200, "ok"}}},
             [](Request&) { return Response{}; });
  auto problems = UndocumentedRoutes(router);
  ASSERT_EQ(problems.size(), 2u) << ::testing::PrintToString(problems);
  EXPECT_NE(problems[0].find("query parameter q has no example"),
            std::string::npos);
  EXPECT_NE(problems[1].find("request body application/json has no example"),
            std::string::npos);
}

// One status, several media types: a path parameter that names a JSON or a
// PNG result.
TEST(OpenApi, AResponseListsSeveralMediaTypes) {
  Router router;
  const nlohmann::json png = {{"type", "string"},
                              {"contentMediaType", "image/png"}};
  router.Add("GET", "/r/{name}",
             {.summary = "s",
              .responses = {{200,
                             "ok",
                             "application/json",
                             {{"type", "object"}},
                             {{"image/png", png}}}}},
             [](Request&) { return Response{}; });
  EXPECT_TRUE(UndocumentedRoutes(router).empty());
  const auto content = BuildOpenApi(
      router)["paths"]["/r/{name}"]["get"]["responses"]["200"]["content"];
  ASSERT_EQ(content.size(), 2u);
  EXPECT_EQ(content["application/json"]["schema"]["type"], "object");
  EXPECT_EQ(content["image/png"]["schema"], png);

  Router twice;
  twice.Add("GET", "/r",
            {.summary = "s",
             .responses = {{200,
                            "ok",
                            "image/png",
                            png,
                            {{"application/json", {}}, {"image/png", png}}}}},
            [](Request&) { return Response{}; });
  const auto problems = UndocumentedRoutes(twice);
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].find("'image/png' twice"), std::string::npos);

  // The weld results and the artifacts: their PNGs are documented.
  testing::TestApi api;
  const auto doc = BuildOpenApi(*api.router);
  for (const char* path : {"/api/v1/jobs/{id}/weld/{result}",
                           "/api/v1/jobs/{id}/artifacts/{name}"}) {
    const auto& ok = doc["paths"][path]["get"]["responses"]["200"]["content"];
    EXPECT_TRUE(ok.contains("image/png")) << path;
    EXPECT_TRUE(ok.contains("application/json")) << path;
  }
}

}  // namespace
}  // namespace utcell::api
