#include "storage/artifact_repository.h"

#include <utility>

#include "storage/ids.h"

namespace utcell::storage {

ArtifactRepository::ArtifactRepository(Database& db, Clock clock)
    : db_(db), clock_(std::move(clock)) {}

std::string ArtifactRepository::Put(std::string_view job_id,
                                    std::string_view name,
                                    std::string_view content_type,
                                    std::span<const std::byte> data) {
  std::string etag = ContentEtag(data);
  auto s = db_.Cached(
      "INSERT INTO job_artifacts (job_id, name, content_type, etag, data, "
      "created_at) VALUES (:job, :name, :type, :etag, :data, :now) "
      "ON CONFLICT (job_id, name) DO UPDATE SET content_type = "
      "excluded.content_type, etag = excluded.etag, data = excluded.data, "
      "created_at = excluded.created_at");
  s->BindText(":job", job_id);
  s->BindText(":name", name);
  s->BindText(":type", content_type);
  s->BindText(":etag", etag);
  s->BindBlobNoCopy(":data", data);
  s->BindText(":now", FormatTimestamp(clock_()));
  s->Run();
  return etag;
}

std::string ArtifactRepository::Put(std::string_view job_id,
                                    std::string_view name,
                                    std::string_view content_type,
                                    std::string_view data) {
  return Put(job_id, name, content_type,
             std::as_bytes(std::span<const char>(data)));
}

std::optional<Artifact> ArtifactRepository::Get(std::string_view job_id,
                                                std::string_view name) {
  auto s = db_.Cached(
      "SELECT content_type, etag, data, created_at FROM job_artifacts "
      "WHERE job_id = :job AND name = :name");
  s->BindText(":job", job_id);
  s->BindText(":name", name);
  if (!s->Step()) return std::nullopt;
  Artifact a;
  a.job_id = std::string(job_id);
  a.name = std::string(name);
  a.content_type = s->ColumnText(0);
  a.etag = s->ColumnText(1);
  a.data = s->ColumnBlob(2);
  a.created_at = s->ColumnText(3);
  return a;
}

std::optional<ArtifactInfo> ArtifactRepository::Stat(std::string_view job_id,
                                                     std::string_view name) {
  auto s = db_.Cached(
      "SELECT name, content_type, etag, length(data), created_at "
      "FROM job_artifacts WHERE job_id = :job AND name = :name");
  s->BindText(":job", job_id);
  s->BindText(":name", name);
  if (!s->Step()) return std::nullopt;
  return ArtifactInfo{s->ColumnText(0), s->ColumnText(1), s->ColumnText(2),
                      s->ColumnInt64(3), s->ColumnText(4)};
}

std::vector<ArtifactInfo> ArtifactRepository::List(std::string_view job_id) {
  auto s = db_.Cached(
      "SELECT name, content_type, etag, length(data), created_at "
      "FROM job_artifacts WHERE job_id = :job ORDER BY name");
  s->BindText(":job", job_id);
  std::vector<ArtifactInfo> items;
  while (s->Step()) {
    items.push_back({s->ColumnText(0), s->ColumnText(1), s->ColumnText(2),
                     s->ColumnInt64(3), s->ColumnText(4)});
  }
  return items;
}

bool ArtifactRepository::Delete(std::string_view job_id,
                                std::string_view name) {
  auto s = db_.Cached(
      "DELETE FROM job_artifacts WHERE job_id = :job AND name = :name");
  s->BindText(":job", job_id);
  s->BindText(":name", name);
  s->Run();
  return db_.Changes() > 0;
}

}  // namespace utcell::storage
