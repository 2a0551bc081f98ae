#pragma once

#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "api/http.h"

namespace utcell::api {

/// One validation failure: a JSON Pointer into the request and what is wrong
/// there.
struct FieldError {
  std::string pointer;
  std::string message;
};

/// An error a handler reports to the client; turned into RFC 9457 problem+json
/// by ProblemResponse. Throw it from handlers; anything else that escapes a
/// handler is mapped by MapException.
class ApiError : public std::exception {
 public:
  ApiError(int status, std::string title, std::string detail,
           std::vector<FieldError> errors = {});

  int status() const noexcept { return status_; }
  const std::string& title() const noexcept { return title_; }
  const std::string& detail() const noexcept { return detail_; }
  const std::vector<FieldError>& errors() const noexcept { return errors_; }
  const char* what() const noexcept override { return detail_.c_str(); }

  /// Extra members of the problem object (e.g. "estimate" for an oversized
  /// job).
  ApiError& WithMember(std::string name, nlohmann::json value);
  /// Extra response headers (e.g. Allow, Retry-After).
  ApiError& WithHeader(std::string name, std::string value);
  const nlohmann::json& members() const noexcept { return members_; }
  const std::vector<std::pair<std::string, std::string>>& headers()
      const noexcept {
    return headers_;
  }

  static ApiError BadRequest(std::string detail);
  static ApiError NotFound(std::string detail);
  static ApiError Conflict(std::string detail);
  static ApiError Unprocessable(std::string pointer, std::string message);
  static ApiError Unprocessable(std::vector<FieldError> errors);
  static ApiError UnsupportedMediaType(std::string got,
                                       std::vector<std::string> accepted);
  static ApiError PayloadTooLarge(std::string detail);

 private:
  int status_;
  std::string title_;
  std::string detail_;
  std::vector<FieldError> errors_;
  nlohmann::json members_ = nlohmann::json::object();
  std::vector<std::pair<std::string, std::string>> headers_;
};

/// The standard reason phrase for a status ("Unprocessable Content").
std::string_view StatusTitle(int status);

/// A problem+json response for `error`, with `instance` the request path.
Response ProblemResponse(const ApiError& error, std::string_view instance = {});

/// A problem+json response with just a status and detail.
Response ProblemResponse(int status, std::string detail,
                         std::string_view instance = {});

/// The problem object of a failed job (GET /api/v1/jobs/{id} "error"): the
/// RFC 9457 members type ("about:blank"), title ("STAGE failed") and
/// detail, the stage that failed ("planning", "cell", "scanning", "imaging",
/// "queue"), and the members of `extra` (an object; anything else is
/// ignored), such as the field, the reason or the records stored.
nlohmann::json JobProblem(const std::string& stage, std::string detail,
                          nlohmann::json extra = nlohmann::json::object());

/// The one place that turns exceptions escaping a handler into responses:
/// ApiError as it is; utcell::InvalidArgument / Infeasible → 422 with the field
/// as a pointer under `pointer_prefix`; nlohmann parse errors → 400 with the
/// byte position; storage errors for a full disk or a locked database → 507 /
/// 503; anything else → 500 (a bug, logged).
Response MapException(std::exception_ptr error, std::string_view instance,
                      std::string_view pointer_prefix = {});

/// Converts an engine field name such as "defects[2].diameter_mm" or
/// "points[3]" into a JSON Pointer ("/defects/2/diameter_mm"), under `prefix`
/// ("/scan").
std::string FieldToPointer(std::string_view prefix, std::string_view field);

}  // namespace utcell::api
