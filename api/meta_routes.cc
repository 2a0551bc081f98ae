// GET /healthz, GET /metrics, GET /api/v1/openapi.json.
#include "api/meta_routes.h"

#include <memory>
#include <mutex>
#include <string>

#include "api/openapi.h"
#include "api/route_table.h"
#include "storage/database.h"

namespace utcell::api {

namespace {

/// GET /healthz
RouteDoc HealthDoc() {
  return {
      .summary = "Liveness and database check",
      .tag = "meta",
      .responses =
          {{200, "The server and its database answer", "application/json",
            schema::Object({{"status", {{"const", "ok"}}}}, {"status"})},
           {503, "The database does not answer", "application/problem+json"}},
      // The server answers it without a token (HttpServer::Authorized).
      .public_route = true};
}

Response Health(ApiContext& context, Request&) {
  ProbeLiveness(context);
  return Response::Json(200, {{"status", "ok"}});
}

/// GET /metrics
RouteDoc GetMetricsDoc() {
  return {
      .summary = "Prometheus metrics (text exposition format 0.0.4)",
      .tag = "meta",
      .responses = {{200, "Request counters and latency histograms by route",
                     "text/plain; version=0.0.4; charset=utf-8",
                     schema::String("Prometheus text exposition")}}};
}

Response GetMetrics(ApiContext& context, Request&) {
  return Response::Bytes(200, "text/plain; version=0.0.4; charset=utf-8",
                         context.metrics->Serialize());
}

/// GET /api/v1/openapi.json
RouteDoc GetOpenApiDoc() {
  return {.summary = "This API as an OpenAPI 3.1 document",
          .tag = "meta",
          .responses = {
              {200, "The OpenAPI document", "application/json",
               schema::Object({{"openapi", schema::String("3.1.0")},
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
                              "An OpenAPI 3.1 document")}}};
}

/// Serves the OpenAPI document of `router`, which it describes; built once,
/// on first use, when every route is registered.
ContextHandler ServeOpenApi(const Router& router) {
  auto cached = std::make_shared<std::string>();
  auto once = std::make_shared<std::once_flag>();
  return [&router, cached, once](ApiContext&, Request&) {
    std::call_once(*once, [&] { *cached = BuildOpenApi(router).dump(1); });
    return Response::Bytes(200, "application/json", *cached);
  };
}

}  // namespace

void RegisterMetaRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"GET", "/healthz", HealthDoc(), Health},
                {"GET", "/metrics", GetMetricsDoc(), GetMetrics},
                {"GET", "/api/v1/openapi.json", GetOpenApiDoc(),
                 ServeOpenApi(router)},
            });
}

void ProbeLiveness(ApiContext& context) {
  // A trivial query proves this thread's connection works.
  context.database().QueryInt64("SELECT 1");
}

}  // namespace utcell::api
