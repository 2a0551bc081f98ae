#include "storage/page.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "storage/database.h"
#include "storage/ids.h"

namespace utcell::storage {
namespace {

struct Row {
  std::int64_t seq;
  std::string name;
};

Row ReadRow(const Statement& s) { return {s.ColumnInt64(0), s.ColumnText(1)}; }

class KeysetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    db_.Execute("CREATE TABLE rows (seq INTEGER PRIMARY KEY, name TEXT)");
    for (int i = 1; i <= 5; ++i) {
      auto s = db_.Prepare("INSERT INTO rows (seq, name) VALUES (:seq, :name)");
      s.BindInt64(":seq", i);
      s.BindText(":name", "row" + std::to_string(i));
      s.Run();
    }
  }

  Page<Row> List(int limit, const std::optional<std::string>& cursor) {
    const Keyset keyset(limit, cursor);
    auto s = db_.Prepare(
        "SELECT seq, name FROM rows WHERE seq < :before ORDER BY seq DESC "
        "LIMIT :limit");
    keyset.Bind(s);
    return keyset.ReadPage(s, ReadRow);
  }

  Database db_{":memory:"};
};

TEST_F(KeysetTest, PagesAreNewestFirstAndEndWithoutCursor) {
  Page<Row> first = List(2, std::nullopt);
  ASSERT_EQ(first.items.size(), 2u);
  EXPECT_EQ(first.items[0].name, "row5");
  EXPECT_EQ(first.items[1].name, "row4");
  EXPECT_EQ(first.next_cursor, EncodeCursor(4));
  Page<Row> second = List(2, first.next_cursor);
  ASSERT_EQ(second.items.size(), 2u);
  EXPECT_EQ(second.items[0].seq, 3);
  EXPECT_EQ(second.items[1].seq, 2);
  Page<Row> last = List(2, second.next_cursor);
  ASSERT_EQ(last.items.size(), 1u);
  EXPECT_EQ(last.items[0].seq, 1);
  EXPECT_FALSE(last.next_cursor);
}

TEST_F(KeysetTest, AnExactlyFullLastPageHasNoCursor) {
  Page<Row> all = List(5, std::nullopt);
  EXPECT_EQ(all.items.size(), 5u);
  EXPECT_FALSE(all.next_cursor);
}

TEST(Keyset, StartsBelowTheCursorsSeq) {
  EXPECT_EQ(Keyset(1, std::nullopt).before(), INT64_MAX);
  EXPECT_EQ(Keyset(1000, EncodeCursor(42)).before(), 42);
  EXPECT_EQ(Keyset(7, std::nullopt).limit(), 7);
}

TEST(Keyset, RefusesALimitOutOfRange) {
  for (int limit : {0, -1, 1001}) {
    try {
      Keyset(limit, std::nullopt);
      FAIL() << limit;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(
          std::string(e.what()),
          "limit must be between 1 and 1000, not " + std::to_string(limit));
    }
  }
}

TEST(Keyset, RefusesACursorItDidNotMake) {
  try {
    Keyset(10, std::string("nope"));
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()),
              "cursor 'nope' is not a cursor from this list");
  }
}

}  // namespace
}  // namespace utcell::storage
