#pragma once
// Shared by the fuzz targets that go through the router: the server's route
// table and job modes over an in-memory, migrated SQLite database, with fixture
// parts and a job that inputs name by placeholder, and the response oracle.

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "api/context.h"
#include "api/http.h"
#include "api/routes.h"
#include "server/jobs/job_modes.h"
#include "storage/database.h"
#include "storage/migrations.h"

namespace utcell::fuzz {

/// Aborts (a libFuzzer finding) with a message on stderr.
[[noreturn]] inline void Fail(const std::string& why,
                              const api::Response& response) {
  std::fprintf(stderr, "FUZZ ORACLE: %s\nstatus %d, content type %s\n%s\n",
               why.c_str(), response.status, response.content_type.c_str(),
               response.body.substr(0, 2000).c_str());
  std::abort();
}

/// The contract for any request (shared/API.md): never a 5xx for bad input
/// except 503 (queue full, locked database) and 507 (disk full); every 4xx is
/// problem+json whose "status" matches the response.
inline void CheckResponse(const api::Response& response) {
  const int s = response.status;
  if (s < 100 || s > 599) Fail("status out of range", response);
  if (s >= 500 && s != 503 && s != 507) Fail("a 5xx for a request", response);
  if (s >= 400) {
    if (response.content_type != "application/problem+json")
      Fail("an error that is not problem+json", response);
    nlohmann::json body = nlohmann::json::parse(response.body, nullptr, false);
    if (body.is_discarded() || !body.is_object())
      Fail("a problem body that is not a JSON object", response);
    if (!body.contains("status") || body["status"] != s)
      Fail("a problem whose status member disagrees", response);
  }
}

/// The whole route table with the plan, through_transmission and diagnostic
/// job modes. Fixtures: a semi-enclosed box, a plate, a tube, a branch weld and
/// one job (made completed); inputs refer to them as @BOX@, @PLATE@, @TUBE@,
/// @WELD@ and @JOB@. No job is ever queued by an input (max_queued_jobs is 0
/// after the fixtures, so a valid job gets its 503 after full validation), so
/// the in-memory event table stays bounded over millions of inputs.
class FuzzApi {
 public:
  static FuzzApi& Instance() {
    static FuzzApi* api = new FuzzApi();  // never destroyed: no exit-time order
    return *api;
  }

  /// Replaces the placeholders by the fixtures' ids.
  std::string Substitute(std::string text) const {
    for (const auto& [key, id] : ids_) {
      for (size_t at = 0; (at = text.find(key, at)) != std::string::npos;) {
        text.replace(at, key.size(), id);
        at += id.size();
      }
    }
    return text;
  }

  /// Dispatches `request` (path and query parsed by the caller) inside a
  /// transaction that is rolled back afterwards (repositories nest theirs as
  /// savepoints), so every input meets the same database.
  api::Response Dispatch(api::Request& request) {
    if (!fixtures_done_) return router_->Dispatch(request);
    storage::Transaction keep_nothing(db_);
    return router_->Dispatch(request);
  }

  api::Response Call(std::string method, std::string target, std::string body,
                     std::string content_type) {
    api::Request r;
    r.method = std::move(method);
    r.target = std::move(target);
    if (!api::ParseTarget(r.target, r.path, r.query)) {
      api::Response bad;
      bad.status = 400;
      return bad;
    }
    if (!content_type.empty())
      r.headers.insert_or_assign("Content-Type", content_type);
    r.body = std::move(body);
    return Dispatch(r);
  }

 private:
  FuzzApi() : db_(storage::OpenAndMigrate(":memory:")) {
    context_.metrics = &metrics_;
    context_.events = &events_;
    context_.database = [this]() -> storage::Database& { return db_; };
    context_.diagnostics = true;
    for (jobs::JobMode& mode : jobs::BuiltInJobModes({}))
      context_.job_modes[mode.name] = mode.submission;
    router_ = api::BuildRouter(context_);

    AddPart("@BOX@", R"({"name": "box", "material": "pmma",
      "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
                "height_mm": 400, "thickness_mm": 12},
      "defects": [{"type": "disc", "surface": "x+", "center_mm": [200, 200],
                   "diameter_mm": 3, "depth_mm": 6, "transmission": 0}]})");
    AddPart("@PLATE@", R"({"name": "plate", "material": "gfrp",
      "shape": {"type": "plate", "length_mm": 300, "width_mm": 200,
                "thickness_mm": 5}})");
    AddPart("@TUBE@", R"({"name": "tube", "material": "steel",
      "shape": {"type": "tube", "outer_diameter_mm": 100, "thickness_mm": 5,
                "length_mm": 300, "open_ends": 2}})");
    AddPart("@WELD@", R"({"name": "branch", "material": "steel",
      "shape": {"type": "branch_weld", "r1_mm": 300, "r2_mm": 350,
                "z0k_mm": -800, "gamma_deg": 0}})");
    api::Response job = Call("POST", "/api/v1/jobs",
                             Substitute(R"({"mode": "plan", "part_id": "@BOX@",
      "scan": {"surface": "x+", "region_mm": {"u": [150, 350], "v": [150, 250]},
               "step_pitch_mm": 10, "sampling_pitch_mm": 2}})"),
                             "application/json");
    if (job.status != 202) Fail("fixture job not accepted", job);
    std::string job_id = nlohmann::json::parse(job.body)["id"];
    ids_.emplace_back("@JOB@", job_id);
    db_.Execute("UPDATE jobs SET state = 'completed' WHERE id = '" + job_id +
                "'");
    context_.limits.max_queued_jobs = 0;
    fixtures_done_ = true;
  }

  void AddPart(std::string key, const std::string& json) {
    api::Response r = Call("POST", "/api/v1/parts", json, "application/json");
    if (r.status != 201) Fail("fixture part not created", r);
    ids_.emplace_back(std::move(key), nlohmann::json::parse(r.body)["id"]);
  }

  storage::Database db_;
  api::Metrics metrics_;
  api::JobEvents events_;
  api::ApiContext context_;
  std::unique_ptr<api::Router> router_;
  std::vector<std::pair<std::string, std::string>> ids_;
  bool fixtures_done_ = false;
};

}  // namespace utcell::fuzz
