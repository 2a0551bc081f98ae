#pragma once

// A temporary file for bytes produced out of order and read back in order:
// a scan plan's trajectory.bin, whose sections grow a block of points at a
// time (server/plan_pipeline.cc), spilled to disk so that neither the plan
// nor its encoding is ever whole in memory, then copied into the database in
// one short transaction.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>

namespace utcell::server {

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

  /// `bytes` at `offset` (the file grows as needed; a gap reads as zeros).
  /// Throws std::system_error (ENOSPC: the disk is full).
  void WriteAt(std::uint64_t offset, std::span<const std::byte> bytes);
  /// Bytes [offset, offset + out.size()). Throws std::system_error, and
  /// std::out_of_range past the end of what was written.
  void ReadAt(std::uint64_t offset, std::span<std::byte> out) const;
  /// The end of the furthest write.
  std::uint64_t size() const { return size_; }

 private:
  int fd_ = -1;
  std::uint64_t size_ = 0;
};

/// Where a database's spill files go: its own directory (the disk that will
/// hold the data anyway), or the system's temporary directory for an
/// in-memory database ("", ":memory:", "file:" URIs).
std::filesystem::path SpillDirectoryFor(const std::string& database_path);

}  // namespace utcell::server
