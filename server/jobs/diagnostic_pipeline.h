#pragma once

#include "api/context.h"
#include "server/jobs/pipeline.h"

namespace utcell::jobs {

/// Mode "diagnostic": a queue self-test for operators and for the server's own
/// tests. It runs `steps` steps of `step_ms` each, saving a checkpoint after
/// every step in the same transaction as a row of its result, reports progress,
/// honours cancel and shutdown, and resumes after a crash from the last
/// committed step. Its result is the artifact "diagnostic" listing the steps
/// that ran, in order, each once. Optional `fail_at_step` makes the step fail,
/// to exercise the failure path. Only available when the server runs with
/// --diagnostics.
class DiagnosticPipeline : public Pipeline {
 public:
  void Run(JobContext& context) override;
};

/// Validation of a diagnostic job request: {"mode":"diagnostic",
/// "diagnostic":{"steps":1..100000,"step_ms":0..10000,"fail_at_step":n}}.
api::JobMode DiagnosticJobMode();

}  // namespace utcell::jobs
