#include "storage/scan_schema.h"

#include <gtest/gtest.h>

#include <string>

#include "storage/database.h"
#include "storage/scan_repository.h"
#include "tests/storage/scan_tables.h"

namespace utcell::storage {
namespace {

using testing::ScanTablesSchemaOf;

constexpr std::string_view kJobReference =
    " REFERENCES jobs(id) ON DELETE CASCADE";

void InsertScan(Database& db, const std::string& job,
                std::string_view compression) {
  Statement s = db.Prepare(
      "INSERT INTO scans (job_id, settings_json, samples_per_record, "
      "record_layout, compression, zstd_level, records_expected, created_at) "
      "VALUES (:job, '{}', 4, 1, :compression, 1, 1, "
      "'2026-01-01T00:00:00.000Z')");
  s.BindText(":job", job);
  s.BindText(":compression", compression);
  s.Step();
}

void InsertChunk(Database& db, const std::string& job, int id) {
  Statement chunk = db.Prepare(
      "INSERT INTO scan_chunks (id, job_id, first_record, record_count, "
      "u_min, u_max, v_min, v_max, records) VALUES (:id, :job, 0, 1, 0, 0, "
      "0, 0, x'00')");
  chunk.BindInt64(":id", id);
  chunk.BindText(":job", job);
  chunk.Step();
  Statement samples =
      db.Prepare("INSERT INTO scan_samples VALUES (:id, 8, x'0102')");
  samples.BindInt64(":id", id);
  samples.Step();
}

TEST(ScanSchemaTest, TheTwoHomesDifferOnlyInWhatTheJobIdReferences) {
  std::string main_database(CreateScanTablesSql(ScanTablesHome::kMainDatabase));
  const std::size_t at = main_database.find(kJobReference);
  ASSERT_NE(at, std::string::npos);
  EXPECT_EQ(main_database.find(kJobReference, at + 1), std::string::npos);
  main_database.erase(at, kJobReference.size());
  EXPECT_EQ(main_database, CreateScanTablesSql(ScanTablesHome::kScanFile));
  // The view stays the same text on every call.
  EXPECT_EQ(CreateScanTablesSql(ScanTablesHome::kScanFile).data(),
            CreateScanTablesSql(ScanTablesHome::kScanFile).data());
}

TEST(ScanSchemaTest, BothHomesCreateTheThreeTables) {
  for (ScanTablesHome home :
       {ScanTablesHome::kMainDatabase, ScanTablesHome::kScanFile}) {
    const std::string schema = ScanTablesSchemaOf(home);
    EXPECT_NE(schema.find("table scans: CREATE TABLE scans ("),
              std::string::npos)
        << schema;
    EXPECT_NE(schema.find("table scan_chunks: "), std::string::npos);
    EXPECT_NE(schema.find("table scan_samples: "), std::string::npos);
  }
}

// In the main database a job's scan goes with the job, chunks and samples
// included.
TEST(ScanSchemaTest, InTheMainDatabaseDeletingTheJobDeletesItsScan) {
  Database db(":memory:");
  db.Execute("CREATE TABLE jobs (id TEXT NOT NULL UNIQUE)");
  db.Execute(CreateScanTablesSql(ScanTablesHome::kMainDatabase));
  db.Execute("INSERT INTO jobs VALUES ('j1'), ('j2')");
  InsertScan(db, "j1", "none");
  InsertChunk(db, "j1", 1);
  InsertScan(db, "j2", "none");
  InsertChunk(db, "j2", 2);
  EXPECT_THROW(InsertScan(db, "no_such_job", "none"), Error);
  db.Execute("DELETE FROM jobs WHERE id = 'j1'");
  EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM scans"), 1);
  EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM scan_chunks"), 1);
  EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM scan_samples"), 1);
}

// A scan file has no jobs table: its one scan references nothing, and its
// own tables still cascade.
TEST(ScanSchemaTest, InAScanFileTheScanNeedsNoJobRow) {
  Database db(":memory:");
  db.Execute(CreateScanTablesSql(ScanTablesHome::kScanFile));
  InsertScan(db, "j1", "none");
  InsertChunk(db, "j1", 1);
  db.Execute("DELETE FROM scans");
  EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM scan_samples"), 0);
}

TEST(ScanSchemaTest, EveryStoredCompressionIsAllowedAndNoOther) {
  Database db(":memory:");
  db.Execute(CreateScanTablesSql(ScanTablesHome::kScanFile));
  const struct {
    const char* job;
    SampleCompression compression;
  } scans[] = {{"j1", SampleCompression::kNone},
               {"j2", SampleCompression::kZstd},
               {"j3", SampleCompression::kBitpack}};
  for (const auto& scan : scans)
    EXPECT_NO_THROW(InsertScan(db, scan.job, ToString(scan.compression)))
        << ToString(scan.compression);
  EXPECT_THROW(InsertScan(db, "j0", "lz4"), Error);
}

}  // namespace
}  // namespace utcell::storage
