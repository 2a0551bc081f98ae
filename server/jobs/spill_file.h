#pragma once

// A temporary file for bytes produced out of order and read back in order:
// a scan plan's trajectory.bin, whose sections grow a block of points at a
// time (server/jobs/plan_pipeline.cc), spilled to disk so that neither the plan
// nor its encoding is ever whole in memory, then copied into the database in
// one short transaction.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <span>
#include <string>
#include <string_view>
#include <system_error>

#include "server/jobs/pipeline.h"
#include "storage/artifact_repository.h"

namespace utcell::jobs {

class SpillFile {
 public:
  /// A new, empty file in `directory`, unlinked at once: it has no name,
  /// and its space is given back when it is closed or the process dies.
  /// Throws std::system_error naming the directory.
  explicit SpillFile(const std::filesystem::path& directory);
  ~SpillFile();
  SpillFile(SpillFile&& other) noexcept;
  SpillFile& operator=(SpillFile&& other) noexcept;
  SpillFile(const SpillFile&) = delete;
  SpillFile& operator=(const SpillFile&) = delete;

  /// `bytes` at `offset` (the file grows as needed; a gap reads as zeros;
  /// no bytes, no change). Throws std::system_error (ENOSPC: the disk is
  /// full).
  void WriteAt(std::uint64_t offset, std::span<const std::byte> bytes);
  /// Bytes [offset, offset + out.size()). Throws std::system_error, and
  /// std::out_of_range past the end of what was written.
  void ReadAt(std::uint64_t offset, std::span<std::byte> out) const;
  /// `bytes` at the end of the furthest write.
  void Append(std::span<const std::byte> bytes) { WriteAt(size_, bytes); }
  /// The end of the furthest write.
  std::uint64_t size() const { return size_; }

 private:
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// The pieces a spill file is copied into the database in.
inline constexpr std::size_t kSpillCopyPieceBytes = std::size_t{1} << 20;

/// Stores the spill file's bytes as the artifact `name` of `job_id`: copied
/// in pieces of `piece_bytes` (ArtifactRepository::PutInPieces, which
/// hashes them for the etag on the way), never whole in memory. Throws as
/// PutInPieces and ReadAt; returns the etag.
std::string PutFromSpill(storage::ArtifactRepository& artifacts,
                         std::string_view job_id, std::string_view name,
                         std::string_view content_type, const SpillFile& spill,
                         std::size_t piece_bytes = kSpillCopyPieceBytes);

/// Stores an artifact whose bytes `write` produces once, in order, without
/// knowing their total beforehand (a C-scan's text or mesh encoding): into
/// a spill file in `directory` through the sink it is given, then
/// PutFromSpill. Throws std::system_error for the spill file, and what
/// `write` and PutInPieces throw.
using SpillSink = std::function<void(std::span<const std::byte> bytes)>;
std::string PutSpilled(storage::ArtifactRepository& artifacts,
                       std::string_view job_id, std::string_view name,
                       std::string_view content_type,
                       const std::filesystem::path& directory,
                       const std::function<void(const SpillSink&)>& write);

/// The error of a stage whose spill file of `what` (e.g. "cscan.json")
/// could not be made or written: the file's error and the reason
/// "disk_full" (ENOSPC) or "io_error".
StageError SpillError(const std::string& stage, const std::string& what,
                      const std::system_error& error);

/// Where a database's spill files go: its own directory (the disk that will
/// hold the data anyway), or the system's temporary directory for an
/// in-memory database ("", ":memory:", "file:" URIs).
std::filesystem::path SpillDirectoryFor(const std::string& database_path);

}  // namespace utcell::jobs
