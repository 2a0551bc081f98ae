#pragma once

#include <chrono>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace utcell::api {

/// Case-insensitive header lookup table (HTTP field names are
/// case-insensitive).
struct HeaderLess {
  bool operator()(std::string_view a, std::string_view b) const noexcept;
  using is_transparent = void;
};
using Headers = std::map<std::string, std::string, HeaderLess>;

/// An HTTP request as the handlers see it: already read, already bounded in
/// size, with the target split into a percent-decoded path and query. No socket
/// behind it.
struct Request {
  std::string method;                        ///< "GET", "POST", ...
  std::string target;                        ///< raw request-target, as sent
  std::string path;                          ///< percent-decoded path, no query
  std::map<std::string, std::string> query;  ///< decoded query parameters
  std::map<std::string, std::string> path_params;  ///< from the route pattern
  Headers headers;
  std::string body;

  /// The header's value, or "" when absent.
  std::string_view Header(std::string_view name) const;
  /// Media type of the body without parameters, lower-cased
  /// ("application/json").
  std::string MediaType() const;
  /// The query parameter, or nullopt.
  std::optional<std::string> Query(std::string_view name) const;
};

/// A source of bytes for a streamed response (Server-Sent Events). The server
/// polls it from its I/O thread, so Poll must not block.
class StreamSource {
 public:
  virtual ~StreamSource() = default;
  enum class State { kData, kIdle, kEnd };
  /// Appends whatever is ready to `out`; kIdle when nothing is, kEnd when the
  /// stream is over (after appending any last data).
  virtual State Poll(std::string& out) = 0;
};

/// An HTTP response value. A handler returns one; the server writes it.
struct Response {
  int status = 200;
  std::string content_type = "application/json";
  std::vector<std::pair<std::string, std::string>> headers;
  std::string body;
  /// When set, `body` is sent first and then the stream's data as it comes.
  std::shared_ptr<StreamSource> stream;

  static Response Json(int status, const nlohmann::json& value);
  static Response Bytes(int status, std::string content_type, std::string body);
  Response& With(std::string name, std::string value);
  /// The value of a header set on this response, or "".
  std::string_view Header(std::string_view name) const;
};

/// Percent-decodes a URL component; '+' is a space only when `plus_is_space`.
/// Returns nullopt for a malformed escape.
std::optional<std::string> PercentDecode(std::string_view in,
                                         bool plus_is_space);

/// Splits a request-target into decoded path and query map. Returns false when
/// the target is malformed (bad escape, not origin-form).
bool ParseTarget(std::string_view target, std::string& path,
                 std::map<std::string, std::string>& query);

}  // namespace utcell::api
