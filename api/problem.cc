#include "api/problem.h"

#include <iostream>

#include "engine/core/errors.h"
#include "storage/database.h"

namespace utcell::api {

ApiError::ApiError(int status, std::string title, std::string detail,
                   std::vector<FieldError> errors)
    : status_(status),
      title_(std::move(title)),
      detail_(std::move(detail)),
      errors_(std::move(errors)) {}

ApiError& ApiError::WithMember(std::string name, nlohmann::json value) {
  members_[std::move(name)] = std::move(value);
  return *this;
}

ApiError& ApiError::WithHeader(std::string name, std::string value) {
  headers_.emplace_back(std::move(name), std::move(value));
  return *this;
}

ApiError ApiError::BadRequest(std::string detail) {
  return ApiError(400, "Bad Request", std::move(detail));
}
ApiError ApiError::NotFound(std::string detail) {
  return ApiError(404, "Not Found", std::move(detail));
}
ApiError ApiError::Conflict(std::string detail) {
  return ApiError(409, "Conflict", std::move(detail));
}
ApiError ApiError::Unprocessable(std::string pointer, std::string message) {
  std::string detail = pointer.empty() ? message : pointer + ": " + message;
  return ApiError(422, "Unprocessable Content", std::move(detail),
                  {{std::move(pointer), std::move(message)}});
}
ApiError ApiError::Unprocessable(std::vector<FieldError> errors) {
  std::string detail;
  for (size_t i = 0; i < errors.size() && i < 3; ++i) {
    if (i) detail += "; ";
    detail += errors[i].pointer.empty()
                  ? errors[i].message
                  : errors[i].pointer + ": " + errors[i].message;
  }
  if (errors.size() > 3) {
    detail += "; and " + std::to_string(errors.size() - 3) + " more";
  }
  return ApiError(422, "Unprocessable Content", std::move(detail),
                  std::move(errors));
}
ApiError ApiError::UnsupportedMediaType(std::string got,
                                        std::vector<std::string> accepted) {
  std::string list;
  for (const auto& a : accepted) list += (list.empty() ? "" : ", ") + a;
  ApiError e(415, "Unsupported Media Type",
             "content type '" + (got.empty() ? std::string("(none)") : got) +
                 "' is not accepted here; send one of: " + list);
  e.WithHeader("Accept-Post", list);
  return e;
}
ApiError ApiError::PayloadTooLarge(std::string detail) {
  return ApiError(413, "Content Too Large", std::move(detail));
}

std::string_view StatusTitle(int status) {
  switch (status) {
    case 400:
      return "Bad Request";
    case 401:
      return "Unauthorized";
    case 403:
      return "Forbidden";
    case 404:
      return "Not Found";
    case 405:
      return "Method Not Allowed";
    case 408:
      return "Request Timeout";
    case 409:
      return "Conflict";
    case 411:
      return "Length Required";
    case 413:
      return "Content Too Large";
    case 414:
      return "URI Too Long";
    case 415:
      return "Unsupported Media Type";
    case 422:
      return "Unprocessable Content";
    case 431:
      return "Request Header Fields Too Large";
    case 500:
      return "Internal Server Error";
    case 503:
      return "Service Unavailable";
    case 505:
      return "HTTP Version Not Supported";
    case 507:
      return "Insufficient Storage";
    default:
      return "Error";
  }
}

Response ProblemResponse(const ApiError& error, std::string_view instance) {
  nlohmann::json body = error.members();
  body["type"] = "about:blank";
  body["title"] = error.title();
  body["status"] = error.status();
  body["detail"] = error.detail();
  if (!instance.empty()) body["instance"] = std::string(instance);
  if (!error.errors().empty()) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& e : error.errors()) {
      list.push_back({{"pointer", e.pointer}, {"message", e.message}});
    }
    body["errors"] = std::move(list);
  }
  Response r = Response::Json(error.status(), body);
  r.content_type = "application/problem+json";
  for (const auto& [name, value] : error.headers()) r.With(name, value);
  return r;
}

Response ProblemResponse(int status, std::string detail,
                         std::string_view instance) {
  return ProblemResponse(
      ApiError(status, std::string(StatusTitle(status)), std::move(detail)),
      instance);
}

std::string FieldToPointer(std::string_view prefix, std::string_view field) {
  std::string out(prefix);
  if (field.empty()) return out;
  std::string token;
  auto flush = [&] {
    if (token.empty()) return;
    std::string escaped;
    for (char c : token) {
      if (c == '~') {
        escaped += "~0";
      } else if (c == '/') {
        escaped += "~1";
      } else {
        escaped += c;
      }
    }
    out += "/" + escaped;
    token.clear();
  };
  for (char c : field) {
    if (c == '.' || c == '[' || c == ']') {
      flush();
    } else {
      token += c;
    }
  }
  flush();
  return out;
}

Response MapException(std::exception_ptr error, std::string_view instance,
                      std::string_view pointer_prefix) {
  try {
    std::rethrow_exception(error);
  } catch (const ApiError& e) {
    return ProblemResponse(e, instance);
  } catch (const utcell::InvalidArgument& e) {
    return ProblemResponse(
        ApiError::Unprocessable(FieldToPointer(pointer_prefix, e.field()),
                                e.what()),
        instance);
  } catch (const utcell::Infeasible& e) {
    ApiError api = ApiError::Unprocessable(
        FieldToPointer(pointer_prefix, e.field()), e.what());
    return ProblemResponse(api, instance);
  } catch (const nlohmann::json::parse_error& e) {
    return ProblemResponse(
        ApiError(400, "Bad Request",
                 "malformed JSON at byte " + std::to_string(e.byte) + ": " +
                     e.what())
            .WithMember("position", e.byte),
        instance);
  } catch (const storage::Error& e) {
    if (e.is_full()) {
      return ProblemResponse(
          507, "the database disk is full: " + std::string(e.what()), instance);
    }
    if (e.is_busy()) {
      ApiError busy(503, "Service Unavailable",
                    "the database is busy; retry shortly");
      busy.WithHeader("Retry-After", "1");
      return ProblemResponse(busy, instance);
    }
    if (e.is_constraint()) {
      return ProblemResponse(
          409, "the request conflicts with stored data (" + e.message() + ")",
          instance);
    }
    std::cerr << "storage error on " << instance << ": " << e.what() << "\n";
    return ProblemResponse(500, "internal storage error", instance);
  } catch (const std::invalid_argument& e) {
    // Raised by library code for caller input (e.g. a list limit out of range).
    return ProblemResponse(400, e.what(), instance);
  } catch (const std::bad_alloc&) {
    ApiError oom(503, "Service Unavailable",
                 "the server ran out of memory for this request");
    oom.WithHeader("Retry-After", "5");
    return ProblemResponse(oom, instance);
  } catch (const std::exception& e) {
    std::cerr << "unhandled error on " << instance << ": " << e.what() << "\n";
    return ProblemResponse(500, "internal error", instance);
  } catch (...) {
    std::cerr << "unhandled non-standard exception on " << instance << "\n";
    return ProblemResponse(500, "internal error", instance);
  }
}

nlohmann::json JobProblem(const std::string& stage, std::string detail,
                          nlohmann::json extra) {
  nlohmann::json p =
      extra.is_object() ? std::move(extra) : nlohmann::json::object();
  p["type"] = "about:blank";
  p["title"] = stage + " failed";
  p["stage"] = stage;
  p["detail"] = std::move(detail);
  return p;
}

}  // namespace utcell::api
