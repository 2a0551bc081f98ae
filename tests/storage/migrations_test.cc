#include "storage/migrations.h"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "storage/scan_schema.h"
#include "tests/storage/scan_tables.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using testing::ScanTablesSchema;
using testing::ScanTablesSchemaOf;
using testing::TempDir;

bool HasTable(Database& db, const std::string& name) {
  Statement s = db.Prepare(
      "SELECT COUNT(*) FROM sqlite_schema WHERE type = 'table' "
      "AND name = :name");
  s.BindText(":name", name);
  s.Step();
  return s.ColumnInt64(0) == 1;
}

TEST(MigrationsTest, SchemaHistoryIsContiguousFromOne) {
  std::span<const Migration> all = SchemaMigrations();
  ASSERT_FALSE(all.empty());
  for (std::size_t i = 0; i < all.size(); ++i) {
    EXPECT_EQ(all[i].version, static_cast<int>(i) + 1);
  }
  EXPECT_EQ(LatestSchemaVersion(), all.back().version);
}

TEST(MigrationsTest, FreshDatabaseEndsAtTheLatestVersion) {
  TempDir dir;
  Database db(dir.File("fresh.db"));
  MigrationResult result = Migrate(db);
  EXPECT_EQ(result.from_version, 0);
  EXPECT_EQ(result.to_version, LatestSchemaVersion());
  EXPECT_EQ(db.UserVersion(), LatestSchemaVersion());
  EXPECT_TRUE(HasTable(db, "parts"));
  EXPECT_TRUE(HasTable(db, "jobs"));
  EXPECT_TRUE(HasTable(db, "job_artifacts"));
  // auto_vacuum was set before the first table, so it took effect.
  EXPECT_EQ(db.QueryInt64("PRAGMA auto_vacuum"), 2);
  // A second run is a no-op.
  result = Migrate(db);
  EXPECT_EQ(result.from_version, LatestSchemaVersion());
  EXPECT_EQ(result.to_version, LatestSchemaVersion());
}

TEST(MigrationsTest, OpenAndMigrateReturnsAMigratedConnection) {
  TempDir dir;
  Database db = OpenAndMigrate(dir.File("x.db"));
  EXPECT_EQ(db.UserVersion(), LatestSchemaVersion());
}

// A database written by the version-1 server: built by hand from the version-1
// SQL (as that release would have), with data in it.
TEST(MigrationsTest, VersionOneDatabaseIsMigratedAndKeepsItsData) {
  TempDir dir;
  const std::string path = dir.File("v1.db");
  {
    Database db(path);
    db.Execute(SchemaMigrations()[0].sql);
    db.Execute(
        "INSERT INTO parts (id, name, shape_type, spec_json, created_at) "
        "VALUES ('p1', 'plate', 'plate', '{}', '2024-01-01T00:00:00.000Z');"
        "INSERT INTO jobs (id, mode, state, request_json, part_id, "
        "created_at) VALUES ('j1', 'plan', 'completed', '{}', 'p1', "
        "'2024-01-01T00:00:01.000Z');");
    db.SetUserVersion(1);
    EXPECT_FALSE(HasTable(db, "job_artifacts"));
  }
  Database db(path);
  MigrationResult result = Migrate(db);
  EXPECT_EQ(result.from_version, 1);
  EXPECT_EQ(result.to_version, LatestSchemaVersion());
  EXPECT_TRUE(HasTable(db, "job_artifacts"));
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM jobs WHERE part_id = 'p1'"), 1);
  db.Execute(
      "INSERT INTO job_artifacts (job_id, name, content_type, etag, data, "
      "created_at) VALUES ('j1', 'report.json', 'application/json', '\"e\"', "
      "x'00', '2024-01-01T00:00:02.000Z')");
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM job_artifacts"), 1);
}

// Version 6 moves an artifact's bytes to the end of its row: every artifact
// keeps its bytes, type, etag and time, and the job's cascade still applies.
TEST(MigrationsTest, VersionFiveArtifactsSurviveTheColumnMove) {
  TempDir dir;
  const std::string path = dir.File("v5.db");
  {
    Database db(path);
    Migrate(db, SchemaMigrations().first(5));
    db.Execute(
        "INSERT INTO jobs (id, mode, state, request_json, created_at) VALUES "
        "('j1', 'plan', 'completed', '{}', '2026-01-01T00:00:00.000Z'), "
        "('j2', 'plan', 'completed', '{}', '2026-01-01T00:00:00.000Z');"
        "INSERT INTO job_artifacts VALUES ('j1', 'trajectory.bin', "
        "'application/octet-stream', '\"t\"', x'0102030405', "
        "'2026-01-01T00:00:01.000Z'), ('j2', 'report.json', "
        "'application/json', '\"r\"', CAST('{}' AS BLOB), "
        "'2026-01-01T00:00:02.000Z');");
  }
  Database db(path);
  const MigrationResult result = Migrate(db);
  EXPECT_EQ(result.from_version, 5);
  EXPECT_EQ(result.to_version, LatestSchemaVersion());
  Statement s = db.Prepare(
      "SELECT job_id, name, content_type, etag, hex(data), created_at FROM "
      "job_artifacts ORDER BY job_id");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnText(0), "j1");
  EXPECT_EQ(s.ColumnText(1), "trajectory.bin");
  EXPECT_EQ(s.ColumnText(2), "application/octet-stream");
  EXPECT_EQ(s.ColumnText(3), "\"t\"");
  EXPECT_EQ(s.ColumnText(4), "0102030405");
  EXPECT_EQ(s.ColumnText(5), "2026-01-01T00:00:01.000Z");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnText(4), "7B7D");
  EXPECT_FALSE(s.Step());
  // The last column is the data (zeroblobs stay unexpanded only there).
  Statement cols = db.Prepare("PRAGMA table_info(job_artifacts)");
  std::string last;
  while (cols.Step()) last = cols.ColumnText(1);
  EXPECT_EQ(last, "data");
  db.Execute("DELETE FROM jobs WHERE id = 'j1'");
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM job_artifacts"), 1);
  Statement check = db.Prepare("PRAGMA foreign_key_check");
  EXPECT_FALSE(check.Step());
}

// A database at version 4 as that release left it.
void MakeReleasedVersionFour(Database& db) {
  Migrate(db, SchemaMigrations().first(3));
  Transaction tx(db);
  db.Execute(testing::ReleasedMainDatabaseV4ScanTables());
  db.SetUserVersion(4);
  tx.Commit();
}

TEST(MigrationsTest, FreshDatabaseHasTheOneDefinitionOfTheScanTables) {
  Database db(":memory:");
  Migrate(db);
  EXPECT_EQ(ScanTablesSchema(db),
            ScanTablesSchemaOf(ScanTablesHome::kMainDatabase));
}

// Version 5 widens scans.compression in place: a version-4 scan keeps its
// chunks and samples (no cascade), "bitpack" is accepted afterwards and other
// names are still refused; the scan tables end as a fresh database's, byte
// for byte.
TEST(MigrationsTest, VersionFourScansSurviveTheBitpackMigration) {
  TempDir dir;
  const std::string path = dir.File("v4.db");
  {
    Database db(path);
    MakeReleasedVersionFour(db);
    db.Execute(
        "INSERT INTO jobs (id, mode, state, request_json, created_at) VALUES "
        "('j1', 'through_transmission', 'completed', '{}', "
        "'2026-01-01T00:00:00.000Z');"
        "INSERT INTO scans (job_id, settings_json, samples_per_record, "
        "record_layout, compression, zstd_level, records_expected, "
        "created_at) VALUES ('j1', '{}', 4, 1, 'zstd', 1, 1, "
        "'2026-01-01T00:00:00.000Z');"
        "INSERT INTO scan_chunks (id, job_id, first_record, record_count, "
        "u_min, u_max, v_min, v_max, records) VALUES (1, 'j1', 0, 1, 0, 0, "
        "0, 0, x'00');"
        "INSERT INTO scan_samples VALUES (1, 8, x'0102');");
    EXPECT_THROW(db.Execute("UPDATE scans SET compression = 'bitpack'"), Error);
  }
  Database db(path);
  const MigrationResult result = Migrate(db);
  EXPECT_EQ(result.from_version, 4);
  EXPECT_EQ(result.to_version, LatestSchemaVersion());
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM scan_chunks"), 1);
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM scan_samples"), 1);
  db.Execute("UPDATE scans SET compression = 'bitpack'");
  EXPECT_THROW(db.Execute("UPDATE scans SET compression = 'lz4'"), Error);
  // A second connection sees the new schema too.
  Database other(path);
  other.Execute("UPDATE scans SET compression = 'none'");
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM scans WHERE compression = "
                          "'none'"),
            1);
  Statement check = db.Prepare("PRAGMA integrity_check");
  ASSERT_TRUE(check.Step());
  EXPECT_EQ(check.ColumnTextView(0), "ok");
  Database fresh(":memory:");
  Migrate(fresh);
  EXPECT_EQ(ScanTablesSchema(db), ScanTablesSchema(fresh));
  // The job's cascade still reaches the chunks and samples.
  db.Execute("DELETE FROM jobs WHERE id = 'j1'");
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM scan_samples"), 0);
}

TEST(MigrationsTest, NewerDatabaseIsRefusedWithAClearMessage) {
  Database db(":memory:");
  db.SetUserVersion(7);
  const Migration three[] = {{1, "CREATE TABLE a (x)"},
                             {2, "CREATE TABLE b (x)"},
                             {3, "CREATE TABLE c (x)"}};
  try {
    Migrate(db, three);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kSchemaTooNew);
    EXPECT_EQ(e.message(),
              "database schema version 7 is newer than this server supports "
              "(3); upgrade utcell or use another --db");
  }
  EXPECT_EQ(db.UserVersion(), 7);
  EXPECT_FALSE(HasTable(db, "a"));
}

TEST(MigrationsTest, NewerThanTheRealSchemaIsRefused) {
  Database db(":memory:");
  db.SetUserVersion(LatestSchemaVersion() + 1);
  EXPECT_THROW(Migrate(db), Error);
}

TEST(MigrationsTest, FailingStepRollsBackToThePreviousVersion) {
  Database db(":memory:");
  const Migration steps[] = {
      {1, "CREATE TABLE a (x)"},
      // The first statement succeeds, the second fails: both must vanish.
      {2, "CREATE TABLE b (x); INSERT INTO no_such_table VALUES (1)"},
      {3, "CREATE TABLE c (x)"},
  };
  try {
    Migrate(db, steps);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(e.message().find("migration to schema version 2 failed"),
              std::string::npos)
        << e.what();
    EXPECT_NE(e.sql().find("no_such_table"), std::string::npos);
  }
  EXPECT_EQ(db.UserVersion(), 1);
  EXPECT_TRUE(HasTable(db, "a"));
  EXPECT_FALSE(HasTable(db, "b"));
  EXPECT_FALSE(HasTable(db, "c"));
  EXPECT_FALSE(db.InTransaction());
}

TEST(MigrationsTest, StepsRunInOrderFromTheCurrentVersion) {
  Database db(":memory:");
  const Migration first[] = {{1, "CREATE TABLE log (v INTEGER)"},
                             {2, "INSERT INTO log VALUES (2)"}};
  EXPECT_EQ(Migrate(db, first).to_version, 2);
  const Migration more[] = {{1, "CREATE TABLE log (v INTEGER)"},
                            {2, "INSERT INTO log VALUES (2)"},
                            {3, "INSERT INTO log VALUES (3)"},
                            {4, "INSERT INTO log VALUES (4)"}};
  MigrationResult result = Migrate(db, more);
  EXPECT_EQ(result.from_version, 2);
  EXPECT_EQ(result.to_version, 4);
  Statement s = db.Prepare("SELECT group_concat(v) FROM log");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnText(0), "2,3,4");  // step 2 ran once
}

TEST(MigrationsTest, MisorderedMigrationsAreAProgrammingError) {
  Database db(":memory:");
  const Migration gap[] = {{1, "SELECT 1"}, {3, "SELECT 1"}};
  EXPECT_THROW(Migrate(db, gap), std::invalid_argument);
  const Migration backwards[] = {{2, "SELECT 1"}, {1, "SELECT 1"}};
  EXPECT_THROW(Migrate(db, backwards), std::invalid_argument);
  EXPECT_EQ(db.UserVersion(), 0);
}

}  // namespace
}  // namespace utcell::storage
