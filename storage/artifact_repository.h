#pragma once

// Results of a job (trajectory JSON, feasibility report, C-scan PNG/JSON/CSV,
// meshes), stored whole as blobs and served with an entity-tag.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "storage/clock.h"
#include "storage/database.h"

struct sqlite3_blob;

namespace utcell::storage {

/// One artifact with its bytes.
struct Artifact {
  std::string job_id;
  std::string name;  ///< e.g. "cscan.png", "trajectory.json"
  std::string content_type;
  std::string etag;  ///< strong entity-tag, quotes included (ContentEtag)
  std::vector<std::byte> data;
  std::string created_at;  ///< time of the last Put
};

/// An artifact without its bytes (for listings and If-None-Match checks).
struct ArtifactInfo {
  std::string name;
  std::string content_type;
  std::string etag;
  std::int64_t size_bytes = 0;
  std::string created_at;
};

/// One artifact's bytes read piece by piece at any offset (incremental blob
/// I/O), for a blob too large to hold whole (a scan's trajectory.bin). An
/// open reader keeps a read on the row: a change of the artifact (Put,
/// Delete) makes the next Read throw Error (SQLITE_ABORT). Same thread rules
/// as the Database, which must outlive it.
class ArtifactReader {
 public:
  /// nullopt when `job_id` has no artifact `name`. Throws Error.
  static std::optional<ArtifactReader> Open(Database& db,
                                            std::string_view job_id,
                                            std::string_view name);
  ~ArtifactReader();
  ArtifactReader(ArtifactReader&& other) noexcept;
  ArtifactReader& operator=(ArtifactReader&& other) noexcept;
  ArtifactReader(const ArtifactReader&) = delete;
  ArtifactReader& operator=(const ArtifactReader&) = delete;

  std::uint64_t size() const { return size_; }
  /// Bytes [offset, offset + out.size()) into `out`. Throws
  /// std::out_of_range past the end, Error when SQLite fails.
  void Read(std::uint64_t offset, std::span<std::byte> out) const;

 private:
  ArtifactReader(Database& db, sqlite3_blob* blob);
  Database* db_ = nullptr;
  sqlite3_blob* blob_ = nullptr;
  std::uint64_t size_ = 0;
};

/// Artifacts in one Database (same thread rules as Database). Methods throw
/// Error.
class ArtifactRepository {
 public:
  explicit ArtifactRepository(Database& db, Clock clock = SystemClock());

  /// Stores (or replaces) `name` of `job_id` and returns its etag, which
  /// depends only on the bytes. Throws Error kConstraint if the job does not
  /// exist.
  std::string Put(std::string_view job_id, std::string_view name,
                  std::string_view content_type,
                  std::span<const std::byte> data);
  /// Same, for text content (JSON, CSV).
  std::string Put(std::string_view job_id, std::string_view name,
                  std::string_view content_type, std::string_view data);

  /// Same, for `size` bytes that `produce` hands over piece by piece, in
  /// order, through the writer it is given; it is called once. The row is
  /// inserted with a zeroblob and the pieces written by incremental blob I/O,
  /// then the etag of what was written in place, so neither the caller nor
  /// SQLite holds the whole blob and the record is never rebuilt. Atomic on
  /// its own (a savepoint inside the caller's transaction): when the pieces
  /// do not add up to `size` it throws Error (kOther), what `produce` throws
  /// passes through, and either way nothing of the new row remains.
  using PieceWriter = std::function<void(std::span<const std::byte> piece)>;
  std::string PutInPieces(
      std::string_view job_id, std::string_view name,
      std::string_view content_type, std::uint64_t size,
      const std::function<void(const PieceWriter& write)>& produce);

  std::optional<Artifact> Get(std::string_view job_id, std::string_view name);
  /// Metadata only; does not read the blob.
  std::optional<ArtifactInfo> Stat(std::string_view job_id,
                                   std::string_view name);
  /// The artifacts of a job, sorted by name (empty for an unknown job).
  std::vector<ArtifactInfo> List(std::string_view job_id);
  /// Returns false if there was no such artifact.
  bool Delete(std::string_view job_id, std::string_view name);

 private:
  Database& db_;
  Clock clock_;
};

}  // namespace utcell::storage
