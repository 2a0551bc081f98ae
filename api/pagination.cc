#include "api/pagination.h"

#include <utility>

#include "api/openapi.h"
#include "api/problem.h"
#include "api/validate.h"
#include "storage/ids.h"

namespace utcell::api {

PageQuery ParsePageQuery(const Request& request) {
  PageQuery page;
  page.limit = static_cast<int>(
      QueryNumber(request, "limit", {.min = 1, .max = 1000, .integer = true})
          .value_or(50));
  page.cursor = request.Query("cursor");
  if (page.cursor && !storage::DecodeCursor(*page.cursor)) {
    throw ApiError::Unprocessable("/query/cursor",
                                  "is not a cursor of this list");
  }
  return page;
}

std::vector<QueryParam> PageQueryParams() {
  return {{"limit", "integer", "page size, 1–1000 (default 50)", false, 50},
          {"cursor", "string", "next_cursor of the previous page", false,
           storage::EncodeCursor(1)}};
}

nlohmann::json PageSchema(const nlohmann::json& item_schema) {
  return schema::Object(
      {{"items", schema::Array(item_schema)},
       {"next_cursor", schema::Nullable(schema::String(
                           "The cursor of the next page; null on the last"))}},
      {"items", "next_cursor"});
}

nlohmann::json PageJson(nlohmann::json items,
                        const std::optional<std::string>& next_cursor) {
  return {{"items", std::move(items)},
          {"next_cursor", next_cursor ? nlohmann::json(*next_cursor)
                                      : nlohmann::json(nullptr)}};
}

}  // namespace utcell::api
