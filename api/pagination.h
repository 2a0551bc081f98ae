#pragma once
// The query and the answer of the newest-first list routes (GET /api/v1/jobs,
// GET /api/v1/parts): `limit` and `cursor` in, {"items", "next_cursor"} out.
// storage::Keyset pages the rows.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "api/http.h"
#include "api/router.h"

namespace utcell::api {

/// A list route's page request.
struct PageQuery {
  int limit = 50;
  std::optional<std::string> cursor;  ///< a previous page's next_cursor
};

/// Reads `limit` (an integer 1–1000, default 50) and `cursor`. Throws ApiError
/// 422 naming /query/limit when the limit is not such an integer, and
/// /query/cursor when the cursor is not one a list made (DecodeCursor).
PageQuery ParsePageQuery(const Request& request);

/// The `limit` and `cursor` query parameters, documented.
std::vector<QueryParam> PageQueryParams();

/// The schema of a page of `item_schema`: {"items": [...], "next_cursor":
/// string or null}, both required.
nlohmann::json PageSchema(const nlohmann::json& item_schema);

/// {"items": items, "next_cursor": next_cursor, or null on the last page}.
nlohmann::json PageJson(nlohmann::json items,
                        const std::optional<std::string>& next_cursor);

}  // namespace utcell::api
