#include "storage/artifact_repository.h"

#include <sqlite3.h>

#include <climits>
#include <optional>
#include <stdexcept>
#include <utility>

#include "storage/ids.h"

namespace utcell::storage {
namespace {

// The row of `name` of `job_id`, for incremental blob I/O on it.
std::optional<std::int64_t> ArtifactRowId(Database& db, std::string_view job_id,
                                          std::string_view name) {
  auto s = db.Cached(
      "SELECT rowid FROM job_artifacts WHERE job_id = :job AND name = :name");
  s->BindText(":job", job_id);
  s->BindText(":name", name);
  if (!s->Step()) return std::nullopt;
  return s->ColumnInt64(0);
}

// A blob handle on `column` of the artifact row; throws Error.
sqlite3_blob* OpenArtifactBlob(Database& db, const char* column,
                               std::int64_t rowid, bool writable) {
  sqlite3_blob* blob = nullptr;
  if (const int rc = sqlite3_blob_open(db.handle(), "main", "job_artifacts",
                                       column, rowid, writable ? 1 : 0, &blob);
      rc != SQLITE_OK) {
    sqlite3_blob_close(blob);
    throw Error(rc, sqlite3_errmsg(db.handle()));
  }
  return blob;
}

}  // namespace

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

std::string ArtifactRepository::PutInPieces(
    std::string_view job_id, std::string_view name,
    std::string_view content_type, std::uint64_t size,
    const std::function<void(const PieceWriter& write)>& produce) {
  if (size > static_cast<std::uint64_t>(INT_MAX))
    throw Error(ErrorKind::kOther, SQLITE_TOOBIG,
                "artifact " + std::string(name) + " of " +
                    std::to_string(size) +
                    " bytes exceeds SQLite's 2 GiB blob limit");
  // One pass: the row goes in with a zeroblob and a placeholder etag of the
  // final etag's length (ContentEtag's hash has a fixed width), the pieces
  // are hashed as they are written, and the etag is then written in place
  // through a blob handle on its column. An UPDATE of the etag would rebuild
  // the whole record, blob included.
  const std::string placeholder = ContentEtag(0, size);
  // A savepoint inside the caller's transaction, or a transaction of its
  // own: no reader ever sees the zeroblob or the placeholder, and a failure
  // leaves nothing behind. The blob handles are closed before it ends.
  Transaction tx(db_);
  {
    auto s = db_.Cached(
        "INSERT INTO job_artifacts (job_id, name, content_type, etag, "
        "created_at, data) VALUES (:job, :name, :type, :etag, :now, "
        "zeroblob(:size)) ON CONFLICT (job_id, name) DO UPDATE SET "
        "content_type = excluded.content_type, etag = excluded.etag, "
        "created_at = excluded.created_at, data = excluded.data");
    s->BindText(":job", job_id);
    s->BindText(":name", name);
    s->BindText(":type", content_type);
    s->BindText(":etag", placeholder);
    s->BindText(":now", FormatTimestamp(clock_()));
    s->BindInt64(":size", static_cast<std::int64_t>(size));
    s->Run();
  }
  const std::optional<std::int64_t> rowid = ArtifactRowId(db_, job_id, name);
  if (!rowid)
    throw Error(ErrorKind::kOther, SQLITE_INTERNAL,
                "artifact " + std::string(name) + " vanished while written");
  const auto open = [&](const char* column) {
    return OpenArtifactBlob(db_, column, *rowid, /*writable=*/true);
  };
  const auto write_at = [&](sqlite3_blob* blob, const void* data, size_t n,
                            std::uint64_t offset) {
    if (const int rc = sqlite3_blob_write(blob, data, static_cast<int>(n),
                                          static_cast<int>(offset));
        rc != SQLITE_OK)
      throw Error(rc, sqlite3_errmsg(db_.handle()));
  };
  const auto close = [&](sqlite3_blob* blob) {
    if (const int rc = sqlite3_blob_close(blob); rc != SQLITE_OK)
      throw Error(rc, sqlite3_errmsg(db_.handle()));
  };
  const auto too_many = [&] {
    return Error(ErrorKind::kOther, SQLITE_MISUSE,
                 "artifact " + std::string(name) +
                     ": the pieces hold more than " + std::to_string(size) +
                     " bytes");
  };
  ContentHash hash;
  std::uint64_t offset = 0;
  sqlite3_blob* data = open("data");
  try {
    produce([&](std::span<const std::byte> piece) {
      if (piece.size() > size - offset) throw too_many();
      if (piece.empty()) return;
      write_at(data, piece.data(), piece.size(), offset);
      hash.Update(piece);
      offset += piece.size();
    });
  } catch (...) {
    sqlite3_blob_close(data);
    throw;
  }
  close(data);
  if (offset != size)
    throw Error(ErrorKind::kOther, SQLITE_MISUSE,
                "artifact " + std::string(name) + ": the pieces hold " +
                    std::to_string(offset) + " bytes, not " +
                    std::to_string(size));
  const std::string etag = ContentEtag(hash.Digest(), size);
  sqlite3_blob* tag = open("etag");
  try {
    write_at(tag, etag.data(), etag.size(), 0);
  } catch (...) {
    sqlite3_blob_close(tag);
    throw;
  }
  close(tag);
  tx.Commit();
  return etag;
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

std::optional<ArtifactReader> ArtifactReader::Open(Database& db,
                                                   std::string_view job_id,
                                                   std::string_view name) {
  const std::optional<std::int64_t> rowid = ArtifactRowId(db, job_id, name);
  if (!rowid) return std::nullopt;
  return ArtifactReader(
      db, OpenArtifactBlob(db, "data", *rowid, /*writable=*/false));
}

ArtifactReader::ArtifactReader(Database& db, sqlite3_blob* blob)
    : db_(&db),
      blob_(blob),
      size_(static_cast<std::uint64_t>(sqlite3_blob_bytes(blob))) {}

ArtifactReader::~ArtifactReader() {
  if (blob_ != nullptr) sqlite3_blob_close(blob_);
}

ArtifactReader::ArtifactReader(ArtifactReader&& other) noexcept
    : db_(other.db_), blob_(other.blob_), size_(other.size_) {
  other.blob_ = nullptr;
}

ArtifactReader& ArtifactReader::operator=(ArtifactReader&& other) noexcept {
  if (this != &other) {
    if (blob_ != nullptr) sqlite3_blob_close(blob_);
    db_ = other.db_;
    blob_ = other.blob_;
    size_ = other.size_;
    other.blob_ = nullptr;
  }
  return *this;
}

void ArtifactReader::Read(std::uint64_t offset,
                          std::span<std::byte> out) const {
  if (offset > size_ || out.size() > size_ - offset)
    throw std::out_of_range("artifact read of " + std::to_string(out.size()) +
                            " bytes at " + std::to_string(offset) +
                            " is past its " + std::to_string(size_));
  if (out.empty()) return;
  // Blobs are under SQLite's 1e9-byte limit, so the offsets fit an int.
  if (const int rc =
          sqlite3_blob_read(blob_, out.data(), static_cast<int>(out.size()),
                            static_cast<int>(offset));
      rc != SQLITE_OK)
    throw Error(rc, sqlite3_errmsg(db_->handle()));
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
