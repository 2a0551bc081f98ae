#include "server/jobs/diagnostic_pipeline.h"

#include <thread>

#include "storage/artifact_repository.h"
#include "storage/database.h"

namespace utcell::jobs {

api::JobMode DiagnosticJobMode() {
  api::JobMode mode;
  mode.resumable = true;
  mode.admit = [](api::Validator& v, const nlohmann::json&,
                  const api::ApiContext& context) {
    api::JobAdmission admission;
    if (!context.diagnostics) {
      v.Error(
          "/mode",
          "mode 'diagnostic' is disabled; start the server with --diagnostics");
      return admission;
    }
    v.Object("/diagnostic");
    v.RejectUnknown("/diagnostic", {"steps", "step_ms", "fail_at_step"});
    auto steps = v.Number("/diagnostic/steps",
                          {.min = 1, .max = 100000, .integer = true});
    v.Number("/diagnostic/step_ms", {.min = 0, .max = 10000}, false);
    v.Number("/diagnostic/fail_at_step", {.min = 0, .integer = true}, false);
    admission.estimate = {{"points", steps ? static_cast<int64_t>(*steps) : 0},
                          {"ascan_bytes", 0},
                          {"cell_time_s", 0.0}};
    return admission;
  };
  return mode;
}

void DiagnosticPipeline::Run(JobContext& context) {
  const auto& spec = context.request().at("diagnostic");
  const int64_t steps = spec.at("steps").get<int64_t>();
  const double step_ms = spec.value("step_ms", 0.0);
  const int64_t fail_at = spec.value("fail_at_step", int64_t{-1});
  int64_t next = 0;
  if (context.checkpoint())
    next = context.checkpoint()->value("next_step", int64_t{0});

  storage::Database& db = context.db();
  context.SetState(storage::JobState::kScanning);
  for (int64_t step = next; step < steps; ++step) {
    if (context.ShouldStop()) throw Stopped();
    if (step == fail_at) {
      throw StageError("scanning", "diagnostic failure requested at step " +
                                       std::to_string(step));
    }
    if (step_ms > 0) {
      std::this_thread::sleep_for(
          std::chrono::duration<double, std::milli>(step_ms));
    }
    storage::Transaction tx(db);
    auto insert =
        db.Cached("INSERT INTO diagnostic_steps(job_id, step) VALUES(?, ?)");
    insert->BindText(1, context.job().id);
    insert->BindInt64(2, step);
    insert->Run();
    context.SaveCheckpoint({{"next_step", step + 1}});
    tx.Commit();
    context.Progress(step + 1, steps);
  }
  context.SetState(storage::JobState::kImaging);
  // The result: the steps as stored, so a test can see each ran exactly once.
  nlohmann::json done = nlohmann::json::array();
  auto select = db.Cached(
      "SELECT step FROM diagnostic_steps WHERE job_id = ? ORDER BY step");
  select->BindText(1, context.job().id);
  while (select->Step()) done.push_back(select->ColumnInt64(0));
  select->Reset();
  storage::ArtifactRepository artifacts(db);
  std::string body = nlohmann::json{{"steps", done}}.dump();
  artifacts.Put(context.job().id, "diagnostic", "application/json", body);
}

}  // namespace utcell::jobs
