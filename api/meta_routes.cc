// GET /healthz, GET /metrics, GET /api/v1/openapi.json.
#include <memory>

#include "api/openapi.h"
#include "api/routes.h"
#include "storage/database.h"

namespace utcell::api {

void RegisterMetaRoutes(Router& router, ApiContext& context) {
  router.Add(
      "GET", "/healthz",
      {.summary = "Liveness and database check",
       .tag = "meta",
       .responses =
           {{200, "The server and its database answer", "application/json",
             schema::Object({{"status", {{"const", "ok"}}}}, {"status"})},
            {503, "The database does not answer", "application/problem+json"}},
       // The server answers it without a token (HttpServer::Authorized).
       .public_route = true},
      [&context](Request&) {
        // A trivial query proves this thread's connection works.
        context.database().QueryInt64("SELECT 1");
        return Response::Json(200, {{"status", "ok"}});
      });
  router.Add(
      "GET", "/metrics",
      {.summary = "Prometheus metrics (text exposition format 0.0.4)",
       .tag = "meta",
       .responses = {{200, "Request counters and latency histograms by route",
                      "text/plain; version=0.0.4; charset=utf-8",
                      schema::String("Prometheus text exposition")}}},
      [&context](Request&) {
        return Response::Bytes(200, "text/plain; version=0.0.4; charset=utf-8",
                               context.metrics->Serialize());
      });
  // The document describes the router it is served by; built once, on first
  // use, when every route is registered.
  auto cached = std::make_shared<std::string>();
  auto once = std::make_shared<std::once_flag>();
  router.Add(
      "GET", "/api/v1/openapi.json",
      {.summary = "This API as an OpenAPI 3.1 document",
       .tag = "meta",
       .responses = {{200, "The OpenAPI document", "application/json",
                      schema::Object(
                          {{"openapi", schema::String("3.1.0")},
                           {"info",
                            {{"type", "object"},
                             {"description",
                              "title, version, "
                              "license"},
                             {"properties",
                              {{"title", {{"type", "string"}}},
                               {"version", {{"type", "string"}}}}}}},
                           {"paths",
                            {{"type", "object"},
                             {"description", "Path → method → operation"},
                             {"additionalProperties", true}}},
                           {"components",
                            {{"type", "object"},
                             {"description", "schemas and securitySchemes"},
                             {"additionalProperties", true}}}},
                          {"openapi", "info", "paths"},
                          "An OpenAPI 3.1 document")}}},
      [&router, cached, once](Request&) {
        std::call_once(*once, [&] { *cached = BuildOpenApi(router).dump(1); });
        return Response::Bytes(200, "application/json", *cached);
      });
}

}  // namespace utcell::api
