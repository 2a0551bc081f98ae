#include "storage/database.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "tests/storage/sub_journal_counter.h"
#include "tests/storage/temp_dir.h"

namespace utcell::storage {
namespace {

using testing::TempDir;

std::vector<std::byte> Bytes(std::initializer_list<int> values) {
  std::vector<std::byte> out;
  for (int v : values) out.push_back(static_cast<std::byte>(v));
  return out;
}

TEST(StatementTest, BindsAndReadsEveryTypeByIndex) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (i INTEGER, d REAL, s TEXT, b BLOB, n)");
  const std::vector<std::byte> blob = Bytes({0, 1, 0, 255, 0});
  {
    Statement insert = db.Prepare("INSERT INTO t VALUES (?, ?, ?, ?, ?)");
    insert.BindInt64(1, -9007199254740993LL);
    insert.BindDouble(2, 0.1);
    insert.BindText(3, std::string_view("a\0b", 3));
    insert.BindBlob(4, blob);
    insert.BindNull(5);
    EXPECT_FALSE(insert.Step());
  }
  Statement select = db.Prepare("SELECT i, d, s, b, n FROM t");
  ASSERT_TRUE(select.Step());
  EXPECT_EQ(select.ColumnCount(), 5);
  EXPECT_EQ(select.ColumnName(3), "b");
  EXPECT_EQ(select.ColumnInt64(0), -9007199254740993LL);
  EXPECT_EQ(select.ColumnDouble(1), 0.1);
  EXPECT_EQ(select.ColumnText(2), std::string("a\0b", 3));
  EXPECT_EQ(select.ColumnBlob(3), blob);  // embedded zero bytes survive
  EXPECT_EQ(select.ColumnBlobView(3).size(), 5u);
  EXPECT_TRUE(select.ColumnIsNull(4));
  EXPECT_FALSE(select.ColumnIsNull(3));
  EXPECT_EQ(select.ColumnOptionalText(4), std::nullopt);
  EXPECT_EQ(select.ColumnOptionalInt64(4), std::nullopt);
  EXPECT_EQ(select.ColumnOptionalDouble(4), std::nullopt);
  EXPECT_EQ(select.ColumnOptionalInt64(0), -9007199254740993LL);
  EXPECT_EQ(select.ColumnInt64(4), 0);
  EXPECT_EQ(select.ColumnText(4), "");
  EXPECT_TRUE(select.ColumnBlob(4).empty());
  EXPECT_FALSE(select.Step());
}

TEST(StatementTest, EmptyTextAndBlobAreNotNull) {
  Database db(":memory:");
  Statement s = db.Prepare("SELECT typeof(?1), typeof(?2), length(?2)");
  s.BindText(1, std::string_view());
  s.BindBlob(2, std::span<const std::byte>());
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnText(0), "text");
  EXPECT_EQ(s.ColumnText(1), "blob");
  EXPECT_EQ(s.ColumnInt64(2), 0);
}

TEST(StatementTest, BlobFromStringViewKeepsZeroBytes) {
  Database db(":memory:");
  Statement s = db.Prepare("SELECT ?1, length(?1), typeof(?1)");
  s.BindBlob(1, std::string_view("\0\0x\0", 4));
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnBlob(0), Bytes({0, 0, 'x', 0}));
  EXPECT_EQ(s.ColumnInt64(1), 4);
  EXPECT_EQ(s.ColumnText(2), "blob");
}

TEST(StatementTest, BlobBoundWithoutCopyIsStoredAsGiven) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (id INTEGER PRIMARY KEY, b BLOB)");
  std::vector<std::byte> big(1 << 20);
  for (std::size_t i = 0; i < big.size(); ++i)
    big[i] = static_cast<std::byte>(i * 7);
  {
    auto s = db.Cached("INSERT INTO t (id, b) VALUES (:id, :b)");
    s->BindInt64(":id", 1);
    s->BindBlobNoCopy(":b", big);
    s->Run();
  }
  {
    auto s = db.Cached("INSERT INTO t (id, b) VALUES (:id, :b)");
    s->BindInt64(":id", 2);
    s->BindBlobNoCopy(":b", std::span<const std::byte>());
    s->Run();
  }
  // The row holds its own copy: the buffer may change afterwards.
  const std::vector<std::byte> expected = big;
  std::fill(big.begin(), big.end(), std::byte{0});
  Statement read =
      db.Prepare("SELECT b, typeof(b), length(b) FROM t ORDER BY id");
  ASSERT_TRUE(read.Step());
  EXPECT_EQ(read.ColumnBlob(0), expected);
  ASSERT_TRUE(read.Step());
  EXPECT_EQ(read.ColumnText(1), "blob");
  EXPECT_EQ(read.ColumnInt64(2), 0);
}

TEST(StatementTest, BindsByName) {
  Database db(":memory:");
  Statement s = db.Prepare("SELECT :a + :b, @c, $d, :e IS NULL");
  s.BindInt64(":a", 40);
  s.BindInt64("b", 2);  // bare names are looked up with ':'
  s.BindText("@c", "see");
  s.BindDouble("$d", 2.5);
  s.BindNull(":e");
  EXPECT_EQ(s.ParameterCount(), 5);
  EXPECT_EQ(s.ParameterIndex(":b"), 2);
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnInt64(0), 42);
  EXPECT_EQ(s.ColumnText(1), "see");
  EXPECT_EQ(s.ColumnDouble(2), 2.5);
  EXPECT_EQ(s.ColumnInt64(3), 1);
}

TEST(StatementTest, OptionalBindersBindNullForNullopt) {
  Database db(":memory:");
  Statement s = db.Prepare("SELECT :t IS NULL, :i IS NULL, :t2, :i2");
  s.BindOptionalText(":t", std::nullopt);
  s.BindOptionalInt64(":i", std::nullopt);
  s.BindOptionalText(":t2", std::string("x"));
  s.BindOptionalInt64(":i2", 7);
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnInt64(0), 1);
  EXPECT_EQ(s.ColumnInt64(1), 1);
  EXPECT_EQ(s.ColumnText(2), "x");
  EXPECT_EQ(s.ColumnInt64(3), 7);
}

TEST(StatementTest, UnknownParameterAndColumnThrowRange) {
  Database db(":memory:");
  Statement s = db.Prepare("SELECT :a");
  try {
    s.BindInt64(":nope", 1);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_RANGE);
    EXPECT_NE(e.message().find(":nope"), std::string::npos);
  }
  try {
    s.BindInt64(2, 1);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_RANGE);
  }
  ASSERT_TRUE(s.Step());
  EXPECT_THROW(s.ColumnInt64(1), Error);
  EXPECT_THROW(s.ColumnText(-1), Error);
}

TEST(StatementTest, ResetRerunsWithKeptBindingsAndClearBindingsNulls) {
  Database db(":memory:");
  Statement s = db.Prepare("SELECT :x");
  s.BindInt64(":x", 5);
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnInt64(0), 5);
  s.Reset();
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnInt64(0), 5);
  s.Reset();
  s.ClearBindings();
  ASSERT_TRUE(s.Step());
  EXPECT_TRUE(s.ColumnIsNull(0));
}

TEST(StatementTest, MoveTransfersOwnership) {
  Database db(":memory:");
  Statement a = db.Prepare("SELECT 7");
  Statement b(std::move(a));
  EXPECT_EQ(a.handle(), nullptr);  // NOLINT(bugprone-use-after-move)
  EXPECT_THROW(a.Step(), Error);
  ASSERT_TRUE(b.Step());
  EXPECT_EQ(b.ColumnInt64(0), 7);
  Statement c = db.Prepare("SELECT 8");
  c = std::move(b);
  c.Reset();
  ASSERT_TRUE(c.Step());
  EXPECT_EQ(c.ColumnInt64(0), 7);
  EXPECT_EQ(c.sql(), "SELECT 7");
}

TEST(StatementTest, RefusesMoreThanOneStatement) {
  Database db(":memory:");
  EXPECT_THROW(db.Prepare("SELECT 1; SELECT 2"), Error);
  EXPECT_NO_THROW(db.Prepare("SELECT 1;  \n"));
}

TEST(ErrorTest, SyntaxErrorNamesTheSql) {
  Database db(":memory:");
  try {
    db.Prepare("SELEC oops FROM nowhere");
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_ERROR);
    EXPECT_EQ(e.kind(), ErrorKind::kOther);
    EXPECT_EQ(e.sql(), "SELEC oops FROM nowhere");
    EXPECT_NE(std::string(e.what()).find("SELEC oops FROM nowhere"),
              std::string::npos);
    EXPECT_NE(e.message().find("syntax error"), std::string::npos);
  }
}

TEST(ErrorTest, ExecuteReportsTheFailingStatement) {
  Database db(":memory:");
  try {
    db.Execute("CREATE TABLE a (x); INSERT INTO missing VALUES (1);");
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_NE(e.sql().find("INSERT INTO missing"), std::string::npos);
    EXPECT_EQ(e.sql().find("CREATE TABLE"), std::string::npos);
  }
}

TEST(ErrorTest, ConstraintViolationsCarryExtendedCodes) {
  Database db(":memory:");
  db.Execute(
      "CREATE TABLE p (id TEXT PRIMARY KEY, u TEXT UNIQUE, n TEXT NOT NULL);"
      "CREATE TABLE c (p TEXT REFERENCES p(id));"
      "INSERT INTO p VALUES ('a', 'x', 'n');");
  auto expect = [&](const char* sql, int extended) {
    try {
      db.Prepare(sql).Run();
      ADD_FAILURE() << "expected a constraint error from " << sql;
    } catch (const Error& e) {
      EXPECT_EQ(e.kind(), ErrorKind::kConstraint) << sql;
      EXPECT_TRUE(e.is_constraint());
      EXPECT_FALSE(e.is_busy());
      EXPECT_EQ(e.primary_code(), SQLITE_CONSTRAINT);
      EXPECT_EQ(e.extended_code(), extended) << e.what();
      EXPECT_EQ(e.sql(), sql);
    }
  };
  expect("INSERT INTO p VALUES ('b', 'x', 'n')", SQLITE_CONSTRAINT_UNIQUE);
  expect("INSERT INTO p VALUES ('a', 'y', 'n')", SQLITE_CONSTRAINT_PRIMARYKEY);
  expect("INSERT INTO p VALUES ('b', 'y', NULL)", SQLITE_CONSTRAINT_NOTNULL);
  // Fails only because Database turned foreign_keys on.
  expect("INSERT INTO c VALUES ('zz')", SQLITE_CONSTRAINT_FOREIGNKEY);
}

TEST(ErrorTest, FullDatabaseIsReportedAsFull) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (b BLOB)");
  db.Execute("PRAGMA max_page_count = 20");
  // Bigger than 20 pages of any size.
  std::vector<std::byte> big(2 << 20, std::byte{7});
  Statement s = db.Prepare("INSERT INTO t VALUES (?)");
  s.BindBlob(1, big);
  try {
    s.Run();
    FAIL() << "expected SQLITE_FULL";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kFull);
    EXPECT_TRUE(e.is_full());
    EXPECT_EQ(e.primary_code(), SQLITE_FULL);
  }
}

TEST(ErrorTest, KindFollowsThePrimaryCode) {
  EXPECT_EQ(Error(SQLITE_BUSY_SNAPSHOT, "m").kind(), ErrorKind::kBusy);
  EXPECT_EQ(Error(SQLITE_LOCKED_SHAREDCACHE, "m").kind(), ErrorKind::kBusy);
  EXPECT_EQ(Error(SQLITE_FULL, "m").kind(), ErrorKind::kFull);
  EXPECT_EQ(Error(SQLITE_IOERR_WRITE, "m").kind(), ErrorKind::kOther);
  Error e(SQLITE_CONSTRAINT_CHECK, "boom", "UPDATE x");
  EXPECT_EQ(e.kind(), ErrorKind::kConstraint);
  EXPECT_EQ(e.primary_code(), SQLITE_CONSTRAINT);
  EXPECT_NE(std::string(e.what()).find("boom"), std::string::npos);
  EXPECT_NE(std::string(e.what()).find("UPDATE x"), std::string::npos);
}

TEST(DatabaseTest, ARollbackFileWritesAppendedPagesOnceAndKeepsItsJournal) {
  TempDir dir;
  Database db(dir.File("r.db"),
              {.page_size = 65536, .journal = OpenOptions::Journal::kRollback});
  {
    Statement mode = db.Prepare("PRAGMA journal_mode");
    ASSERT_TRUE(mode.Step());
    EXPECT_EQ(mode.ColumnText(0), "persist");
  }
  EXPECT_EQ(db.QueryInt64("PRAGMA synchronous"), 2);  // FULL
  EXPECT_EQ(db.QueryInt64("PRAGMA foreign_keys"), 1);
  db.Execute("CREATE TABLE t (b BLOB)");
  EXPECT_EQ(db.QueryInt64("PRAGMA auto_vacuum"), 0);
  EXPECT_EQ(db.QueryInt64("PRAGMA page_size"), 65536);
  // 8 MiB appended in one transaction: SQLite journals only the pages that
  // existed when it began (the schema page, the table's root), not the
  // appended ones, so the journal stays a few pages long.
  {
    Transaction tx(db);
    Statement insert = db.Prepare("INSERT INTO t VALUES (zeroblob(1048576))");
    for (int i = 0; i < 8; ++i) {
      insert.Step();
      insert.Reset();
    }
    tx.Commit();
  }
  EXPECT_FALSE(std::filesystem::exists(dir.File("r.db-wal")));
  ASSERT_TRUE(std::filesystem::exists(dir.File("r.db-journal")));
  EXPECT_LT(std::filesystem::file_size(dir.File("r.db-journal")), 4u * 65536);
  EXPECT_GE(std::filesystem::file_size(dir.File("r.db")), 8u << 20);
}

TEST(DatabaseTest, FileIsOpenedInWalWithForeignKeysAndIncrementalVacuum) {
  TempDir dir;
  Database db(dir.File("a.db"));
  EXPECT_FALSE(db.is_memory());
  EXPECT_EQ(db.filename(), dir.File("a.db"));
  Statement mode = db.Prepare("PRAGMA journal_mode");
  ASSERT_TRUE(mode.Step());
  EXPECT_EQ(mode.ColumnText(0), "wal");
  EXPECT_EQ(db.QueryInt64("PRAGMA synchronous"), 1);  // NORMAL
  EXPECT_EQ(db.QueryInt64("PRAGMA foreign_keys"), 1);
  EXPECT_EQ(db.QueryInt64("PRAGMA busy_timeout"), 5000);
  db.Execute("CREATE TABLE t (x)");
  EXPECT_EQ(db.QueryInt64("PRAGMA auto_vacuum"), 2);  // INCREMENTAL
}

// A file another application marked is refused for writing before the open
// changes it: it keeps its journal mode (header bytes 18, 19: 1 rollback, 2
// WAL). Read-only opens and opens that name its id go ahead.
TEST(DatabaseTest, AFileMarkedByAnotherApplicationIsNotOpenedForWriting) {
  TempDir dir;
  const std::string path = dir.File("other.db");
  {
    sqlite3* raw = nullptr;
    ASSERT_EQ(sqlite3_open(path.c_str(), &raw), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(raw,
                           "PRAGMA application_id = 4242; CREATE TABLE t (x); "
                           "INSERT INTO t VALUES (1)",
                           nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(raw);
  }
  const auto header = [&] {
    std::ifstream in(path, std::ios::binary);
    char bytes[20] = {};
    in.read(bytes, sizeof bytes);
    return std::pair<int, int>(bytes[18], bytes[19]);
  };
  ASSERT_EQ(header(), (std::pair<int, int>(1, 1)));
  try {
    Database db(path);
    ADD_FAILURE() << "opened for writing";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("4242"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(header(), (std::pair<int, int>(1, 1)));
  EXPECT_FALSE(std::filesystem::exists(path + "-wal"));
  Database reader(path, {.mode = OpenOptions::Mode::kReadOnly});
  EXPECT_EQ(reader.QueryInt64("SELECT x FROM t"), 1);
  Database owner(path, {.application_id = 4242});
  EXPECT_EQ(owner.QueryInt64("SELECT x FROM t"), 1);
}

TEST(DatabaseTest, NewFilesTakeThePageSizeExistingOnesKeepTheirs) {
  TempDir dir;
  // page_size asked → what the new file gets (0: SQLite's own default).
  for (const auto& [asked, got] :
       {std::pair{kDefaultPageSize, kDefaultPageSize}, std::pair{4096, 4096},
        std::pair{0, 4096}}) {
    OpenOptions options;
    options.page_size = asked;
    Database db(dir.File("new" + std::to_string(asked) + ".db"), options);
    db.Execute("CREATE TABLE t (x)");
    EXPECT_EQ(db.QueryInt64("PRAGMA page_size"), got) << asked;
    EXPECT_EQ(db.QueryInt64("PRAGMA auto_vacuum"), 2) << asked;  // INCREMENTAL
  }
  // Reopened with the default, a 4 KiB file stays 4 KiB (WAL mode cannot
  // change it; the open must not fail either).
  Database again(dir.File("new4096.db"));
  EXPECT_EQ(again.QueryInt64("PRAGMA page_size"), 4096);
  EXPECT_EQ(OpenOptions{}.page_size, kDefaultPageSize);
}

TEST(DatabaseTest, APageSizeThatSqliteWouldIgnoreIsRefused) {
  TempDir dir;
  for (int size : {256, 3000, 131072, -4096}) {
    OpenOptions options;
    options.page_size = size;
    try {
      Database db(dir.File("bad.db"), options);
      ADD_FAILURE() << "page size " << size << " was accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(std::to_string(size)),
                std::string::npos)
          << e.what();
    }
  }
}

TEST(DatabaseTest, BusyTimeoutIsConfigurable) {
  OpenOptions options;
  options.busy_timeout = std::chrono::milliseconds(250);
  Database db(":memory:", options);
  EXPECT_TRUE(db.is_memory());
  EXPECT_EQ(db.QueryInt64("PRAGMA busy_timeout"), 250);
}

TEST(DatabaseTest, MoveKeepsTheConnectionAndEmptiesTheSource) {
  Database a(":memory:");
  a.Execute("CREATE TABLE t (x); INSERT INTO t VALUES (3)");
  { auto cached = a.Cached("SELECT x FROM t"); }
  Database b(std::move(a));
  EXPECT_EQ(a.handle(), nullptr);  // NOLINT(bugprone-use-after-move)
  EXPECT_THROW(a.Execute("SELECT 1"), Error);
  EXPECT_EQ(b.QueryInt64("SELECT x FROM t"), 3);
  {
    auto cached = b.Cached("SELECT x FROM t");
    ASSERT_TRUE(cached->Step());
    EXPECT_EQ(cached->ColumnInt64(0), 3);
  }
  Database c(":memory:");
  c = std::move(b);
  EXPECT_EQ(c.QueryInt64("SELECT x FROM t"), 3);
}

TEST(DatabaseTest, OpeningSomethingThatIsNotADatabaseFails) {
  TempDir dir;
  {
    std::ofstream junk(dir.File("junk.db"));
    junk << std::string(4096, 'j');
  }
  try {
    Database db(dir.File("junk.db"));
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_NOTADB);
  }
  OpenOptions must_exist;
  must_exist.mode = OpenOptions::Mode::kReadWrite;
  try {
    Database db(dir.File("missing.db"), must_exist);
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_CANTOPEN);
    EXPECT_NE(e.message().find("missing.db"), std::string::npos);
  }
}

TEST(DatabaseTest, ReadOnlyConnectionRefusesWrites) {
  TempDir dir;
  {
    Database db(dir.File("r.db"));
    db.Execute("CREATE TABLE t (x)");
  }
  OpenOptions read_only;
  read_only.mode = OpenOptions::Mode::kReadOnly;
  Database db(dir.File("r.db"), read_only);
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 0);
  try {
    db.Execute("INSERT INTO t VALUES (1)");
    FAIL() << "expected Error";
  } catch (const Error& e) {
    EXPECT_EQ(e.primary_code(), SQLITE_READONLY);
  }
}

TEST(DatabaseTest, CachedStatementsAreReusedAndResetOnRelease) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (x); INSERT INTO t VALUES (1), (2)");
  sqlite3_stmt* first = nullptr;
  {
    auto s = db.Cached("SELECT x FROM t WHERE x >= :min ORDER BY x");
    s->BindInt64(":min", 1);
    ASSERT_TRUE(s->Step());  // left half-read on purpose
    first = s->handle();
    // The same SQL borrowed while in use is a separate statement.
    auto nested = db.Cached("SELECT x FROM t WHERE x >= :min ORDER BY x");
    EXPECT_NE(nested->handle(), first);
    nested->BindInt64(":min", 2);
    ASSERT_TRUE(nested->Step());
    EXPECT_EQ(nested->ColumnInt64(0), 2);
  }
  auto again = db.Cached("SELECT x FROM t WHERE x >= :min ORDER BY x");
  EXPECT_EQ(again->handle(), first);
  // Reset and cleared: :min is NULL now, so no row matches.
  EXPECT_FALSE(again->Step());
}

TEST(DatabaseTest, ChangesAndLastInsertRowid) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (id INTEGER PRIMARY KEY, x)");
  db.Execute("INSERT INTO t (x) VALUES (1), (2), (3)");
  EXPECT_EQ(db.LastInsertRowid(), 3);
  db.Execute("UPDATE t SET x = 0 WHERE id > 1");
  EXPECT_EQ(db.Changes(), 2);
}

TEST(DatabaseTest, UserVersionRoundTrips) {
  Database db(":memory:");
  EXPECT_EQ(db.UserVersion(), 0);
  db.SetUserVersion(12);
  EXPECT_EQ(db.UserVersion(), 12);
}

TEST(TransactionTest, RollsBackInDestructorUnlessCommitted) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (x)");
  {
    Transaction tx(db);
    EXPECT_TRUE(db.InTransaction());
    db.Execute("INSERT INTO t VALUES (1)");
  }
  EXPECT_FALSE(db.InTransaction());
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 0);
  {
    Transaction tx(db, Transaction::Mode::kDeferred);
    db.Execute("INSERT INTO t VALUES (1)");
    tx.Commit();
  }
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 1);
  {
    Transaction tx(db, Transaction::Mode::kExclusive);
    db.Execute("INSERT INTO t VALUES (2)");
    tx.Rollback();
    EXPECT_FALSE(db.InTransaction());
  }
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 1);
}

TEST(TransactionTest, RollsBackWhenAnExceptionUnwinds) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (x UNIQUE)");
  try {
    Transaction tx(db);
    db.Execute("INSERT INTO t VALUES (1)");
    db.Execute("INSERT INTO t VALUES (1)");  // throws
    tx.Commit();
  } catch (const Error& e) {
    EXPECT_TRUE(e.is_constraint());
  }
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 0);
  EXPECT_FALSE(db.InTransaction());
}

TEST(TransactionTest, NestedTransactionIsASavepoint) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (x)");
  {
    Transaction outer(db);
    db.Execute("INSERT INTO t VALUES (1)");
    {
      Transaction inner(db);
      db.Execute("INSERT INTO t VALUES (2)");
    }  // inner rolled back only
    {
      Transaction inner(db);
      db.Execute("INSERT INTO t VALUES (3)");
      {
        Transaction innermost(db);
        db.Execute("INSERT INTO t VALUES (4)");
        innermost.Commit();
      }
      inner.Commit();
    }
    EXPECT_TRUE(db.InTransaction());
    outer.Commit();
  }
  Statement s = db.Prepare("SELECT group_concat(x) FROM t ORDER BY x");
  ASSERT_TRUE(s.Step());
  EXPECT_EQ(s.ColumnText(0), "1,3,4");
  {
    Transaction outer(db);
    Transaction inner(db);
    db.Execute("INSERT INTO t VALUES (5)");
    inner.Commit();
  }  // outer rolls back the committed savepoint too
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 3);
}

TEST(DatabaseTest, WriterWaitsThenFailsBusyAfterTimeout) {
  TempDir dir;
  Database a(dir.File("busy.db"));
  a.Execute("CREATE TABLE t (x)");
  OpenOptions impatient;
  impatient.busy_timeout = std::chrono::milliseconds(50);
  Database b(dir.File("busy.db"), impatient);
  Transaction hold(a);
  a.Execute("INSERT INTO t VALUES (1)");
  try {
    Transaction tx(b);
    FAIL() << "expected SQLITE_BUSY";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), ErrorKind::kBusy);
    EXPECT_TRUE(e.is_busy());
  }
  // WAL: the reader is not blocked by the writer and sees the committed state.
  EXPECT_EQ(b.QueryInt64("SELECT COUNT(*) FROM t"), 0);
  hold.Commit();
  EXPECT_EQ(b.QueryInt64("SELECT COUNT(*) FROM t"), 1);
}

TEST(DatabaseTest, TwoConnectionsWriteConcurrentlyUnderWal) {
  TempDir dir;
  const std::string path = dir.File("concurrent.db");
  {
    Database db(path);
    db.Execute(
        "CREATE TABLE t (writer INTEGER, n INTEGER, UNIQUE (writer, n))");
  }
  constexpr int kPerThread = 300;
  std::atomic<int> failures{0};
  auto writer = [&](int who) {
    try {
      Database db(path);
      for (int n = 0; n < kPerThread; ++n) {
        Transaction tx(db);
        auto s = db.Cached("INSERT INTO t VALUES (:w, :n)");
        s->BindInt64(":w", who);
        s->BindInt64(":n", n);
        s->Run();
        tx.Commit();
        if (n % 50 == 0) {
          // Reads interleave with the other thread's writes.
          db.QueryInt64("SELECT COUNT(*) FROM t");
        }
      }
    } catch (const Error&) {
      ++failures;
    }
  };
  std::thread t1(writer, 1);
  std::thread t2(writer, 2);
  t1.join();
  t2.join();
  EXPECT_EQ(failures.load(), 0);
  Database db(path);
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(*) FROM t"), 2 * kPerThread);
  EXPECT_EQ(db.QueryInt64("SELECT COUNT(DISTINCT writer) FROM t"), 2);
}

TEST(DatabaseTest, TwoThreadsCanCreateTheSameNewFile) {
  TempDir dir;
  const std::string path = dir.File("fresh.db");
  std::atomic<int> failures{0};
  auto open = [&] {
    try {
      Database db(path);
      db.Execute("CREATE TABLE IF NOT EXISTS t (x)");
    } catch (const Error&) {
      ++failures;
    }
  };
  std::thread t1(open);
  std::thread t2(open);
  t1.join();
  t2.join();
  EXPECT_EQ(failures.load(), 0);
  Database db(path);
  Statement mode = db.Prepare("PRAGMA journal_mode");
  ASSERT_TRUE(mode.Step());
  EXPECT_EQ(mode.ColumnText(0), "wal");
}

// Opening a writable connection runs its set-up pragmas; none of them may
// write while already in force: a write's commit would checkpoint a large WAL
// on the opening thread (the database file would grow here).
TEST(DatabaseTest, OpeningAConnectionDoesNotCheckpointTheWal) {
  TempDir dir;
  const std::string path = dir.File("wal.db");
  Database db(path);
  db.Execute("CREATE TABLE t (b BLOB)");
  db.Checkpoint();
  const auto before = std::filesystem::file_size(path);
  db.Execute("PRAGMA wal_autocheckpoint = 0");
  const std::vector<std::byte> big(24 << 20, std::byte{7});  // > 1000 pages
  {
    Transaction tx(db);
    Statement s = db.Prepare("INSERT INTO t VALUES (?)");
    s.BindBlob(1, big);
    s.Run();
    tx.Commit();
  }
  ASSERT_EQ(std::filesystem::file_size(path), before);
  Database other(path);
  EXPECT_EQ(other.QueryInt64("PRAGMA auto_vacuum"), 2);  // INCREMENTAL
  EXPECT_EQ(other.QueryInt64("SELECT length(b) FROM t"),
            static_cast<std::int64_t>(big.size()));
  EXPECT_EQ(std::filesystem::file_size(path), before);
  db.Checkpoint();
  EXPECT_GT(std::filesystem::file_size(path), big.size());
}

TEST(DatabaseTest, IncrementalVacuumShrinksTheFile) {
  TempDir dir;
  const std::string path = dir.File("vacuum.db");
  Database db(path);
  db.Execute("CREATE TABLE t (b BLOB)");
  std::vector<std::byte> big(4 << 20, std::byte{1});
  {
    Statement s = db.Prepare("INSERT INTO t VALUES (?)");
    s.BindBlob(1, big);
    s.Run();
  }
  db.Checkpoint();
  const auto full = std::filesystem::file_size(path);
  EXPECT_GT(full, 4u << 20);
  db.Execute("DELETE FROM t");
  EXPECT_GT(db.QueryInt64("PRAGMA freelist_count"), 0);
  const std::int64_t freed = db.IncrementalVacuum();
  // 4 MiB in pages of the default size.
  EXPECT_GE(freed, (4 << 20) / kDefaultPageSize);
  EXPECT_EQ(db.QueryInt64("PRAGMA freelist_count"), 0);
  db.Checkpoint();
  EXPECT_LT(std::filesystem::file_size(path), full / 4);
}

TEST(DatabaseTest, IncrementalVacuumHonoursMaxPages) {
  Database db(":memory:");
  db.Execute("CREATE TABLE t (b BLOB)");
  Statement s = db.Prepare("INSERT INTO t VALUES (zeroblob(1000000))");
  s.Run();
  db.Execute("DELETE FROM t");
  EXPECT_EQ(db.IncrementalVacuum(10), 10);
  EXPECT_GT(db.IncrementalVacuum(), 0);
  EXPECT_EQ(db.IncrementalVacuum(), 0);
}

TEST(DatabaseTest, SavepointJournalsStayInMemory) {
  testing::SubJournalCounter counter;
  testing::TempDir dir;
  Database db(dir.File("journal.db"));
  db.Execute("CREATE TABLE t (id INTEGER PRIMARY KEY, data BLOB NOT NULL)");
  // Two rows a 16 KiB page: 8 MiB of pages.
  constexpr int kRowBytes = 8000;
  constexpr int kRows = (8 << 20) / kRowBytes;
  {
    Statement fill = db.Prepare(
        "WITH RECURSIVE n(i) AS (SELECT 1 UNION ALL SELECT i + 1 FROM n "
        "WHERE i < :rows) INSERT INTO t (data) SELECT zeroblob(:bytes) FROM "
        "n");
    fill.BindInt64(":rows", kRows);
    fill.BindInt64(":bytes", kRowBytes);
    fill.Run();
  }
  // The pages a savepoint changes that existed before it began go into its
  // journal: 1 MiB, then all 8 MiB, and neither goes to a file (SQLite's
  // default spills past 64 KiB).
  Transaction outer(db);
  const auto change = [&](int rows) {
    Transaction savepoint(db);
    Statement update =
        db.Prepare("UPDATE t SET data = randomblob(:bytes) WHERE id <= :n");
    update.BindInt64(":bytes", kRowBytes);
    update.BindInt64(":n", rows);
    update.Run();
    savepoint.Commit();
  };
  change((1 << 20) / kRowBytes);
  change(kRows);
  outer.Commit();
  EXPECT_EQ(counter.files(), 0);
  EXPECT_EQ(db.QueryInt64("SELECT count(*) FROM t WHERE data = "
                          "zeroblob(8000)"),
            0);
}

}  // namespace
}  // namespace utcell::storage
