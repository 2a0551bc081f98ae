#include "api/artifact_response.h"

#include <utility>

#include "api/problem.h"
#include "storage/artifact_repository.h"

namespace utcell::api {

Response ArtifactResponse(ApiContext& context, const Request& request,
                          const std::string& job_id, const std::string& name) {
  storage::ArtifactRepository artifacts(context.database());
  auto info = artifacts.Stat(job_id, name);
  if (!info) throw ApiError::NotFound("job '" + job_id + "' has no " + name);
  if (request.Header("If-None-Match") == info->etag) {
    Response r;
    r.status = 304;
    r.content_type = info->content_type;
    r.With("ETag", info->etag).With("Cache-Control", "private, max-age=3600");
    return r;
  }
  auto artifact = artifacts.Get(job_id, name);
  if (!artifact)
    throw ApiError::NotFound("job '" + job_id + "' has no " + name);
  std::string body(reinterpret_cast<const char*>(artifact->data.data()),
                   artifact->data.size());
  Response r = Response::Bytes(200, artifact->content_type, std::move(body));
  r.With("ETag", artifact->etag).With("Cache-Control", "private, max-age=3600");
  return r;
}

storage::JobRecord RequireFinishedJob(ApiContext& context,
                                      const std::string& id,
                                      std::string_view results) {
  storage::JobRepository jobs(context.database());
  auto job = jobs.Get(id);
  if (!job) throw ApiError::NotFound("no job with id '" + id + "'");
  if (!storage::IsTerminal(job->state)) {
    throw ApiError::Conflict(
        "job '" + id + "' is " + std::string(storage::ToString(job->state)) +
        "; " + std::string(results) + " are served once it has finished");
  }
  return *job;
}

}  // namespace utcell::api
