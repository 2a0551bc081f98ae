#include "server/jobs/spill_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <stdexcept>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

namespace utcell::jobs {
namespace {

[[noreturn]] void ThrowErrno(int error, const std::string& what) {
  throw std::system_error(error, std::generic_category(), what);
}

}  // namespace

SpillFile::SpillFile(const std::filesystem::path& directory) {
  std::string name = (directory / "utcell-spill-XXXXXX").string();
  std::vector<char> buffer(name.begin(), name.end());
  buffer.push_back('\0');
  fd_ = ::mkostemp(buffer.data(), O_CLOEXEC);
  if (fd_ < 0) {
    const int error = errno;
    ThrowErrno(error, "creating a spill file in " + directory.string());
  }
  if (::unlink(buffer.data()) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    ThrowErrno(error, "unlinking the spill file " + std::string(buffer.data()));
  }
}

SpillFile::~SpillFile() {
  if (fd_ >= 0) ::close(fd_);
}

SpillFile::SpillFile(SpillFile&& other) noexcept
    : fd_(std::exchange(other.fd_, -1)), size_(std::exchange(other.size_, 0)) {}

SpillFile& SpillFile::operator=(SpillFile&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = std::exchange(other.fd_, -1);
    size_ = std::exchange(other.size_, 0);
  }
  return *this;
}

void SpillFile::WriteAt(std::uint64_t offset,
                        std::span<const std::byte> bytes) {
  if (bytes.empty()) return;
  const std::byte* p = bytes.data();
  std::size_t left = bytes.size();
  std::uint64_t at = offset;
  while (left > 0) {
    const ssize_t n = ::pwrite(fd_, p, left, static_cast<off_t>(at));
    if (n <= 0) {
      const int error = n == 0 ? EIO : errno;
      if (error == EINTR) continue;
      ThrowErrno(error, "writing the spill file");
    }
    p += n;
    left -= static_cast<std::size_t>(n);
    at += static_cast<std::uint64_t>(n);
  }
  size_ = std::max(size_, offset + bytes.size());
}

void SpillFile::ReadAt(std::uint64_t offset, std::span<std::byte> out) const {
  if (offset > size_ || out.size() > size_ - offset)
    throw std::out_of_range("spill file: bytes [" + std::to_string(offset) +
                            ", " + std::to_string(offset + out.size()) +
                            ") past its " + std::to_string(size_));
  std::byte* p = out.data();
  std::size_t left = out.size();
  std::uint64_t at = offset;
  while (left > 0) {
    const ssize_t n = ::pread(fd_, p, left, static_cast<off_t>(at));
    if (n < 0) {
      const int error = errno;
      if (error == EINTR) continue;
      ThrowErrno(error, "reading the spill file");
    }
    if (n == 0)
      throw std::out_of_range("spill file: it ends before " +
                              std::to_string(offset + out.size()));
    p += n;
    left -= static_cast<std::size_t>(n);
    at += static_cast<std::uint64_t>(n);
  }
}

std::string PutFromSpill(storage::ArtifactRepository& artifacts,
                         std::string_view job_id, std::string_view name,
                         std::string_view content_type, const SpillFile& spill,
                         std::size_t piece_bytes) {
  const std::uint64_t size = spill.size();
  return artifacts.PutInPieces(
      job_id, name, content_type, size,
      [&](const storage::ArtifactRepository::PieceWriter& write) {
        std::vector<std::byte> piece(std::max<std::size_t>(piece_bytes, 1));
        for (std::uint64_t offset = 0; offset < size;) {
          const auto bytes = static_cast<std::size_t>(
              std::min<std::uint64_t>(piece.size(), size - offset));
          spill.ReadAt(offset, std::span(piece).first(bytes));
          write(std::span<const std::byte>(piece).first(bytes));
          offset += bytes;
        }
      });
}

std::string PutSpilled(storage::ArtifactRepository& artifacts,
                       std::string_view job_id, std::string_view name,
                       std::string_view content_type,
                       const std::filesystem::path& directory,
                       const std::function<void(const SpillSink&)>& write) {
  SpillFile spill(directory);
  write([&](std::span<const std::byte> bytes) { spill.Append(bytes); });
  return PutFromSpill(artifacts, job_id, name, content_type, spill);
}

StageError SpillError(const std::string& stage, const std::string& what,
                      const std::system_error& error) {
  return StageError(
      stage,
      what + " could not be spilled to a temporary file: " + error.what(),
      {{"reason", error.code() == std::errc::no_space_on_device ? "disk_full"
                                                                : "io_error"}});
}

std::filesystem::path SpillDirectoryFor(const std::string& database_path) {
  if (database_path.empty() || database_path == ":memory:" ||
      database_path.rfind("file:", 0) == 0)
    return std::filesystem::temp_directory_path();
  const std::filesystem::path parent =
      std::filesystem::path(database_path).parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace utcell::jobs
