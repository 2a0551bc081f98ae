#pragma once
// Keyset pagination of the newest-first lists (jobs, parts): a page is the rows
// with seq below the cursor's, by seq descending; the next cursor encodes the
// last row's seq (EncodeCursor), so pages stay stable while rows are added.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "storage/database.h"
#include "storage/ids.h"

namespace utcell::storage {

/// A page of a newest-first listing.
template <typename T>
struct Page {
  std::vector<T> items;
  std::optional<std::string> next_cursor;  ///< nullopt on the last page
};

/// Where a page starts and how long it is.
class Keyset {
 public:
  static constexpr int kMaxLimit = 1000;

  /// `limit` in 1..kMaxLimit; `cursor` a previous page's next_cursor (nullopt:
  /// the first page). Throws std::invalid_argument for a limit out of range or
  /// a cursor that DecodeCursor rejects.
  Keyset(int limit, const std::optional<std::string>& cursor);

  /// Binds `:before` (rows have seq < before) and `:limit` (one row more than
  /// the page, to tell whether another page follows). The statement must be a
  /// SELECT ... WHERE seq < :before ... ORDER BY seq DESC LIMIT :limit.
  void Bind(Statement& statement) const;

  /// Steps the bound `statement` and reads up to `limit` rows with
  /// `read(statement)`, whose result has a `seq`; next_cursor is set when a
  /// row follows them.
  template <typename Read>
  auto ReadPage(Statement& statement, Read read) const
      -> Page<decltype(read(statement))> {
    Page<decltype(read(statement))> page;
    while (statement.Step()) {
      if (static_cast<int>(page.items.size()) == limit_) {
        page.next_cursor = EncodeCursor(page.items.back().seq);
        break;
      }
      page.items.push_back(read(statement));
    }
    return page;
  }

  std::int64_t before() const { return before_; }
  int limit() const { return limit_; }

 private:
  std::int64_t before_;
  int limit_;
};

}  // namespace utcell::storage
