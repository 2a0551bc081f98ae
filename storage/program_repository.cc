#include "storage/program_repository.h"

#include <sqlite3.h>

#include <span>
#include <utility>

#include "storage/ids.h"
#include "storage/page.h"

namespace utcell::storage {
namespace {

constexpr int kIdAttempts = 4;

// Columns 0..6; the zip itself, when read, is column 7.
constexpr std::string_view kColumns =
    "seq, id, name, checksum, summary_json, length(zip), created_at";

ProgramRecord ReadProgram(const Statement& s) {
  ProgramRecord r;
  r.seq = s.ColumnInt64(0);
  r.id = s.ColumnText(1);
  r.name = s.ColumnText(2);
  r.checksum = s.ColumnText(3);
  r.summary_json = s.ColumnText(4);
  r.zip_bytes = s.ColumnInt64(5);
  r.created_at = s.ColumnText(6);
  return r;
}

}  // namespace

ProgramRepository::ProgramRepository(Database& db, Clock clock)
    : db_(db), clock_(std::move(clock)) {}

ProgramRecord ProgramRepository::Insert(const NewProgram& program) {
  const std::string now = FormatTimestamp(clock_());
  std::string sql =
      "INSERT INTO programs (id, name, checksum, summary_json, zip, "
      "created_at) VALUES (:id, :name, :checksum, :summary, :zip, :now) "
      "RETURNING ";
  sql += kColumns;
  for (int attempt = 0;; ++attempt) {
    const std::string id = program.id.value_or(NewId());
    auto s = db_.Cached(sql);
    s->BindText(":id", id);
    s->BindText(":name", program.name);
    s->BindText(":checksum", program.checksum);
    s->BindText(":summary", program.summary_json);
    s->BindBlob(":zip", std::span<const std::byte>(program.zip));
    s->BindText(":now", now);
    try {
      s->Step();
      ProgramRecord record = ReadProgram(*s);
      s->Run();
      return record;
    } catch (const Error& e) {
      if (program.id || attempt + 1 >= kIdAttempts ||
          e.extended_code() != SQLITE_CONSTRAINT_UNIQUE ||
          e.message().find("programs.id") == std::string::npos) {
        throw;
      }
    }
  }
}

std::optional<ProgramRecord> ProgramRepository::Get(std::string_view id,
                                                    bool with_zip) {
  std::string sql = "SELECT ";
  sql += kColumns;
  if (with_zip) sql += ", zip";
  sql += " FROM programs WHERE id = :id";
  auto s = db_.Cached(sql);
  s->BindText(":id", id);
  if (!s->Step()) return std::nullopt;
  ProgramRecord r = ReadProgram(*s);
  if (with_zip) r.zip = s->ColumnBlob(7);
  return r;
}

ProgramPage ProgramRepository::List(int limit,
                                    const std::optional<std::string>& cursor) {
  const Keyset keyset(limit, cursor);
  std::string sql = "SELECT ";
  sql += kColumns;
  sql += " FROM programs WHERE seq < :before ORDER BY seq DESC LIMIT :limit";
  auto s = db_.Cached(sql);
  keyset.Bind(*s);
  return keyset.ReadPage(*s, ReadProgram);
}

ProgramDeleteResult ProgramRepository::Delete(std::string_view id) {
  Transaction tx(db_);
  {
    auto in_use = db_.Cached(
        "SELECT EXISTS (SELECT 1 FROM jobs WHERE state IN ('queued', "
        "'planning', 'scanning', 'imaging') AND json_valid(request_json) AND "
        "json_extract(request_json, '$.motion.program_id') = :id)");
    in_use->BindText(":id", id);
    in_use->Step();
    if (in_use->ColumnInt64(0) != 0) return ProgramDeleteResult::kInUse;
  }
  {
    auto del = db_.Cached("DELETE FROM programs WHERE id = :id");
    del->BindText(":id", id);
    del->Run();
  }
  if (db_.Changes() == 0) return ProgramDeleteResult::kNotFound;
  tx.Commit();
  return ProgramDeleteResult::kDeleted;
}

}  // namespace utcell::storage
