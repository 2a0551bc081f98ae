#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "api/context.h"
#include "server/jobs/pipeline.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {

/// What the built-in modes take from the server's configuration.
struct JobModeOptions {
  /// How a scan job's A-scans are stored (--scan-compression).
  storage::SampleCompression compression = storage::SampleCompression::kNone;
  /// --max-db-bytes (0: none): caps a scan's file and the artifacts.
  std::uint64_t max_db_bytes = 0;
};

/// One mode the server runs, registered once: how POST /api/v1/jobs decodes,
/// validates and estimates its requests (`submission`, with whether an
/// interrupted job resumes) and the pipeline the runner runs its jobs with.
struct JobMode {
  std::string name;
  api::JobMode submission;
  std::unique_ptr<Pipeline> pipeline;
};

/// The modes of this server: "diagnostic" (the queue's self-test, accepted
/// with --diagnostics only), "plan", "through_transmission" and
/// "pulse_echo_weld".
std::vector<JobMode> BuiltInJobModes(const JobModeOptions& options);

}  // namespace utcell::jobs
