#pragma once
// What the result endpoints share: a stored artifact as an HTTP response, and
// the finished job whose results they serve.

#include <string>
#include <string_view>

#include "api/context.h"
#include "api/http.h"
#include "storage/job_repository.h"

namespace utcell::api {

/// Serves the artifact `name` of job `job_id` with its ETag and
/// Cache-Control: 304 (no body) when If-None-Match is its ETag, else 200 with
/// the stored bytes and media type. Throws ApiError 404 when the job has no
/// such artifact.
Response ArtifactResponse(ApiContext& context, const Request& request,
                          const std::string& job_id, const std::string& name);

/// The job `id` once it has finished. Throws ApiError 404 when there is no
/// such job, 409 (naming `results`, e.g. "its A-scans") while it is queued or
/// running.
storage::JobRecord RequireFinishedJob(ApiContext& context,
                                      const std::string& id,
                                      std::string_view results);

}  // namespace utcell::api
