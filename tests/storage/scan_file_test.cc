#include "storage/scan_file.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string_view>
#include <vector>

#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/scan_repository.h"
#include "storage/scan_schema.h"
#include "tests/storage/scan_tables.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using testing::ScanTablesSchema;
using testing::ScanTablesSchemaOf;
using testing::TempDir;

std::vector<ScanRecord> Records(int n, std::int64_t first) {
  std::vector<ScanRecord> records(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    records[static_cast<std::size_t>(i)].u_mm =
        static_cast<double>(first + i) * 0.5;
    records[static_cast<std::size_t>(i)].line = 0;
  }
  return records;
}

std::vector<std::int16_t> Samples(int records, int per_record,
                                  std::int64_t first) {
  std::vector<std::int16_t> samples(
      static_cast<std::size_t>(records * per_record));
  for (std::size_t i = 0; i < samples.size(); ++i)
    samples[i] = static_cast<std::int16_t>(
        (static_cast<std::int64_t>(i) + first * per_record) % 2000 - 1000);
  return samples;
}

// Appends `chunks` chunks of 100 records of 64 samples, one transaction each.
void Append(Database& db, const std::string& job, int chunks) {
  ScanRepository scans(db);
  for (int c = 0; c < chunks; ++c) {
    const std::int64_t first = scans.Info(job)->records_stored;
    Transaction tx(db);
    scans.AppendChunk(job, first, Records(100, first), Samples(100, 64, first));
    tx.Commit();
  }
}

TEST(ScanFilesTest, AnInMemoryDatabaseHasNone) {
  for (const char* path : {":memory:", "", "file:x?mode=memory&cache=shared"}) {
    const ScanFiles files(path);
    EXPECT_FALSE(files.enabled()) << path;
    EXPECT_TRUE(files.JobIds().empty());
    EXPECT_EQ(files.TotalBytes(), 0u);
    EXPECT_FALSE(files.OpenForReading("abc"));
    EXPECT_THROW(files.PathOf("abc"), std::invalid_argument);
  }
}

TEST(ScanFilesTest, AJobIdNamesAFileInTheDirectoryAndNothingElse) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  ASSERT_TRUE(files.enabled());
  EXPECT_EQ(files.directory(), std::filesystem::path(dir.File("u.db.scans")));
  EXPECT_EQ(files.PathOf("0123abcdef_-Z"),
            std::filesystem::path(dir.File("u.db.scans/0123abcdef_-Z.db")));
  for (const char* bad : {"", "../u", "a/b", "a.b", "a b", "\xc3\xa9"})
    EXPECT_THROW(files.PathOf(bad), std::invalid_argument) << bad;
  EXPECT_THROW(files.PathOf(std::string(65, 'a')), std::invalid_argument);
  EXPECT_FALSE(files.OpenForReading("../u"));
}

TEST(ScanFilesTest, AScanWrittenToItsFileReadsBackReadOnly) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  {
    Database db = files.OpenForWriting("job1");
    {
      Statement mode = db.Prepare("PRAGMA journal_mode");
      ASSERT_TRUE(mode.Step());
      EXPECT_EQ(mode.ColumnText(0), "persist");
    }
    EXPECT_EQ(db.QueryInt64("PRAGMA page_size"), kScanFilePageSize);
    EXPECT_EQ(db.QueryInt64("PRAGMA application_id"), kScanFileApplicationId);
    ScanRepository scans(db);
    scans.Create("job1", "{\"gain_db\":20}", 64, 300,
                 SampleCompression::kBitpack);
    Append(db, "job1", 3);
  }
  EXPECT_TRUE(files.Exists("job1"));
  EXPECT_FALSE(files.Exists("job2"));
  EXPECT_EQ(files.JobIds(), std::vector<std::string>{"job1"});
  EXPECT_GE(files.TotalBytes(), 2u * kScanFilePageSize);

  std::optional<Database> db = files.OpenForReading("job1");
  ASSERT_TRUE(db);
  ScanRepository scans(*db);
  const auto info = scans.Info("job1");
  ASSERT_TRUE(info);
  EXPECT_EQ(info->records_stored, 300);
  EXPECT_EQ(info->chunks, 3);
  EXPECT_EQ(info->settings_json, "{\"gain_db\":20}");
  const auto a = scans.Get("job1", 250);
  ASSERT_TRUE(a);
  EXPECT_EQ(a->record.u_mm, 125.0);
  EXPECT_EQ(a->samples, Samples(1, 64, 250));
  EXPECT_FALSE(files.OpenForReading("job2"));

  // Reopened for writing (a resumed job), it appends where it ended.
  db.reset();
  {
    Database w = files.OpenForWriting("job1");
    Append(w, "job1", 1);
  }
  db = files.OpenForReading("job1");
  EXPECT_EQ(ScanRepository(*db).Info("job1")->records_stored, 400);
}

TEST(ScanFilesTest, NeitherKindOfFileIsTakenForTheOther) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  OpenAndMigrate(dir.File("u.db"));
  std::filesystem::create_directories(files.directory());
  std::filesystem::copy_file(dir.File("u.db"), files.PathOf("main"));
  EXPECT_THROW(files.OpenForWriting("main"), Error);
  EXPECT_THROW(files.OpenForReading("main"), Error);
  // A scan file says what it is, and is not migrated as a main database.
  files.OpenForWriting("s");
  {
    Database scan(files.PathOf("s").string(),
                  {.journal = OpenOptions::Journal::kRollback,
                   .application_id = kScanFileApplicationId});
    EXPECT_EQ(scan.QueryInt64("PRAGMA application_id"), kScanFileApplicationId);
  }
  EXPECT_THROW(OpenAndMigrate(files.PathOf("s").string(),
                              {.journal = OpenOptions::Journal::kRollback}),
               Error);
  EXPECT_THROW(OpenAndMigrate(files.PathOf("s").string()), Error);
  // Refused before anything was written: still a rollback-journal file
  // (header bytes 18 and 19 are 2 once a file is in WAL mode).
  {
    std::ifstream header(files.PathOf("s"), std::ios::binary);
    char bytes[20] = {};
    header.read(bytes, sizeof bytes);
    EXPECT_EQ(bytes[18], 1);
    EXPECT_EQ(bytes[19], 1);
  }
  EXPECT_EQ(ScanFiles(dir.File("u.db")).OpenForReading("s")->UserVersion(), 1);
}

TEST(ScanFilesTest, AFreshFileHasTheOneDefinitionOfTheScanTables) {
  TempDir dir;
  Database db = ScanFiles(dir.File("u.db")).OpenForWriting("job1");
  EXPECT_EQ(db.UserVersion(), 1);
  EXPECT_EQ(ScanTablesSchema(db),
            ScanTablesSchemaOf(ScanTablesHome::kScanFile));
}

// A scan file made by the release before, with a scan in it, is read and
// appended to as before, and its schema is what a new file gets.
TEST(ScanFilesTest, AFileOfTheReleaseBeforeOpensAndKeepsItsScan) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  std::filesystem::create_directories(files.directory());
  {
    Database db(files.PathOf("old").string(),
                {.page_size = kScanFilePageSize,
                 .journal = OpenOptions::Journal::kRollback,
                 .application_id = kScanFileApplicationId});
    Transaction tx(db);
    db.Execute(testing::ReleasedScanFileV1());
    db.SetUserVersion(1);
    tx.Commit();
    ScanRepository(db).Create("old", "{}", 64, 300,
                              SampleCompression::kBitpack);
    Append(db, "old", 2);
  }
  std::optional<Database> db = files.OpenForReading("old");
  ASSERT_TRUE(db);
  EXPECT_EQ(db->QueryInt64("PRAGMA application_id"), kScanFileApplicationId);
  EXPECT_EQ(ScanRepository(*db).Info("old")->records_stored, 200);
  EXPECT_EQ(ScanRepository(*db).Get("old", 150)->samples, Samples(1, 64, 150));
  db.reset();
  {
    Database w = files.OpenForWriting("old");
    EXPECT_EQ(w.UserVersion(), 1);
    Append(w, "old", 1);
    Database fresh = files.OpenForWriting("fresh");
    EXPECT_EQ(ScanTablesSchema(w), ScanTablesSchema(fresh));
  }
  db = files.OpenForReading("old");
  EXPECT_EQ(ScanRepository(*db).Info("old")->records_stored, 300);
}

TEST(ScanFilesTest, RemoveDeletesTheFileAndItsJournal) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  {
    Database db = files.OpenForWriting("gone");
    ScanRepository(db).Create("gone", "{}", 64, 100, SampleCompression::kNone);
    Append(db, "gone", 1);
  }
  const std::string journal = files.PathOf("gone").string() + "-journal";
  ASSERT_TRUE(std::filesystem::exists(journal));
  EXPECT_TRUE(files.Remove("gone"));
  EXPECT_FALSE(std::filesystem::exists(files.PathOf("gone")));
  EXPECT_FALSE(std::filesystem::exists(journal));
  EXPECT_FALSE(files.Remove("gone"));
  EXPECT_TRUE(files.JobIds().empty());
  EXPECT_EQ(files.TotalBytes(), 0u);
}

TEST(ScanFilesTest, ACappedFileFailsFullAndKeepsWhatItCommitted) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  Database db = files.OpenForWriting("cap", 8u * kScanFilePageSize);
  ScanRepository scans(db);
  scans.Create("cap", "{}", 64, 100000, SampleCompression::kNone);
  int committed = 0;
  try {
    for (;; ++committed) Append(db, "cap", 1);
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kFull) << e.what();
  }
  EXPECT_GT(committed, 0);
  EXPECT_EQ(scans.Info("cap")->records_stored, 100 * committed);
  EXPECT_LE(std::filesystem::file_size(files.PathOf("cap")),
            8u * kScanFilePageSize);
}

// A writer killed in a commit leaves a hot journal, which read-only
// connections cannot roll back; RollBackInterrupted does, as at a start.
TEST(ScanFilesTest, AWriterKilledInACommitIsRolledBackAtTheNextStart) {
  TempDir dir;
  const ScanFiles files(dir.File("u.db"));
  {
    Database db = files.OpenForWriting("hot");
    ScanRepository(db).Create("hot", "{}", 64, 1000, SampleCompression::kNone);
    Append(db, "hot", 2);
  }
  EXPECT_EQ(files.RollBackInterrupted(), 0);
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // A small page cache makes SQLite write pages into the file inside the
    // transaction, with the old ones journaled; then the process dies.
    Database db = files.OpenForWriting("hot");
    db.Execute("PRAGMA cache_size = 2");
    Transaction tx(db);
    db.Execute("DELETE FROM scan_samples");
    Append(db, "hot", 5);
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  // A damaged file beside it is named, not fatal.
  {
    std::ofstream(files.PathOf("junk"))
        << "not a database, but long enough to be read as one";
  }
  {
    std::ofstream(files.PathOf("junk").string() + "-journal")
        << "nonzero header bytes";
  }
  std::vector<std::pair<std::string, std::string>> failed;
  EXPECT_EQ(files.RollBackInterrupted(&failed), 1);
  ASSERT_EQ(failed.size(), 1u);
  EXPECT_EQ(failed[0].first, "junk");
  EXPECT_EQ(files.RollBackInterrupted(), 0);
  files.Remove("junk");
  std::optional<Database> db = files.OpenForReading("hot");
  ASSERT_TRUE(db);
  EXPECT_EQ(ScanRepository(*db).Info("hot")->records_stored, 200);
  EXPECT_EQ(db->QueryInt64("SELECT count(*) FROM scan_samples"), 2);
  Statement check = db->Prepare("PRAGMA integrity_check");
  ASSERT_TRUE(check.Step());
  EXPECT_EQ(check.ColumnText(0), "ok");
}

TEST(ScanSourceTest, AJobWithAScanFileReadsItElseTheMainDatabase) {
  TempDir dir;
  Database main = OpenAndMigrate(dir.File("u.db"));
  JobRepository jobs(main);
  NewJob job;
  job.mode = "through_transmission";
  job.request_json = "{}";
  const std::string old_job = jobs.Insert(job).id;
  const std::string new_job = jobs.Insert(job).id;
  ScanRepository(main).Create(old_job, "{}", 64, 100, SampleCompression::kNone);
  Append(main, old_job, 1);
  {
    Database db = ScanFiles(main.filename()).OpenForWriting(new_job);
    ScanRepository(db).Create(new_job, "{}", 64, 200, SampleCompression::kNone);
    Append(db, new_job, 2);
  }
  ScanSource old_source(main, old_job);
  EXPECT_FALSE(old_source.in_file());
  EXPECT_EQ(&old_source.db(), &main);
  EXPECT_EQ(ScanRepository(old_source.db()).Info(old_job)->records_stored, 100);
  ScanSource new_source(main, new_job);
  EXPECT_TRUE(new_source.in_file());
  EXPECT_EQ(ScanRepository(new_source.db()).Info(new_job)->records_stored, 200);
  EXPECT_FALSE(ScanRepository(main).Info(new_job));

  Database memory = OpenAndMigrate(":memory:");
  EXPECT_FALSE(ScanSource(memory, new_job).in_file());
}

}  // namespace
}  // namespace utcell::storage
