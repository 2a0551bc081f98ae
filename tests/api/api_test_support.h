#pragma once
// A real ApiContext over an in-memory, migrated SQLite database, for handler
// tests.

#include <memory>

#include "api/context.h"
#include "api/routes.h"
#include "storage/database.h"
#include "storage/migrations.h"

namespace utcell::api::testing {

struct TestApi {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  Metrics metrics;
  JobEvents events;
  ApiContext context;
  std::unique_ptr<Router> router;
  int wakes = 0;

  /// `modes` are added before the router is built.
  explicit TestApi(std::map<std::string, JobMode> modes = {}) {
    context.metrics = &metrics;
    context.events = &events;
    context.database = [this]() -> storage::Database& { return db; };
    context.wake_workers = [this] { ++wakes; };
    context.job_modes = std::move(modes);
    router = BuildRouter(context);
  }

  Response Call(std::string method, std::string target, std::string body = {},
                std::string type = "application/json") {
    Request r;
    r.method = std::move(method);
    r.target = target;
    ParseTarget(target, r.path, r.query);
    if (!body.empty()) r.headers.insert_or_assign("Content-Type", type);
    r.body = std::move(body);
    return router->Dispatch(r);
  }
};

inline nlohmann::json Body(const Response& r) {
  return nlohmann::json::parse(r.body);
}

}  // namespace utcell::api::testing
