#pragma once

// Uploaded robot programs (POST /api/v1/programs, docs/programs.md): the
// zip of VAL3 applications as uploaded, its content hash and the summary
// the VAL3 reader made of it (JSON text: its meaning belongs to api/).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "storage/clock.h"
#include "storage/database.h"
#include "storage/page.h"

namespace utcell::storage {

/// One row of `programs`.
struct ProgramRecord {
  std::int64_t seq = 0;
  std::string id;
  std::string name;
  std::string checksum;
  std::string summary_json;
  std::int64_t zip_bytes = 0;
  /// The zip; filled by Get(id, /*with_zip=*/true) only.
  std::optional<std::vector<std::byte>> zip;
  std::string created_at;
};

struct NewProgram {
  std::optional<std::string> id;  ///< nullopt: generate one (NewId())
  std::string name;
  std::string checksum;
  std::string summary_json;
  std::vector<std::byte> zip;
};

using ProgramPage = Page<ProgramRecord>;

enum class ProgramDeleteResult {
  kDeleted,
  kNotFound,
  kInUse,  ///< a queued or running job's motion names it (HTTP 409)
};

/// Programs in one Database (same thread rules as Database). Methods throw
/// Error.
class ProgramRepository {
 public:
  explicit ProgramRepository(Database& db, Clock clock = SystemClock());

  /// Inserts with created_at = now. Throws Error kConstraint for a
  /// duplicate id.
  ProgramRecord Insert(const NewProgram& program);

  /// With `with_zip` false the zip is not read (zip_bytes is).
  std::optional<ProgramRecord> Get(std::string_view id, bool with_zip = true);

  /// Newest first, without the zips. Same limit/cursor rules as
  /// JobRepository::List (throws std::invalid_argument).
  ProgramPage List(int limit,
                   const std::optional<std::string>& cursor = std::nullopt);

  /// Deletes the program unless a queued or running job's request names it
  /// (request.motion.program_id). One transaction.
  ProgramDeleteResult Delete(std::string_view id);

 private:
  Database& db_;
  Clock clock_;
};

}  // namespace utcell::storage
