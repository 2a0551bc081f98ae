#include "storage/page.h"

#include <stdexcept>

namespace utcell::storage {

Keyset::Keyset(int limit, const std::optional<std::string>& cursor)
    : before_(INT64_MAX), limit_(limit) {
  if (limit < 1 || limit > kMaxLimit) {
    throw std::invalid_argument("limit must be between 1 and " +
                                std::to_string(kMaxLimit) + ", not " +
                                std::to_string(limit));
  }
  if (cursor) {
    std::optional<std::int64_t> seq = DecodeCursor(*cursor);
    if (!seq) {
      throw std::invalid_argument("cursor '" + *cursor +
                                  "' is not a cursor from this list");
    }
    before_ = *seq;
  }
}

void Keyset::Bind(Statement& statement) const {
  statement.BindInt64(":before", before_);
  statement.BindInt64(":limit", static_cast<std::int64_t>(limit_) + 1);
}

}  // namespace utcell::storage
