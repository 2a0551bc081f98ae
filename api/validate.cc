#include "api/validate.h"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <sstream>

namespace utcell::api {

std::string_view JsonTypeName(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null:
      return "null";
    case nlohmann::json::value_t::object:
      return "object";
    case nlohmann::json::value_t::array:
      return "array";
    case nlohmann::json::value_t::string:
      return "string";
    case nlohmann::json::value_t::boolean:
      return "boolean";
    case nlohmann::json::value_t::number_integer:
    case nlohmann::json::value_t::number_unsigned:
    case nlohmann::json::value_t::number_float:
      return "number";
    default:
      return "value";
  }
}

nlohmann::json ParseJsonBody(const Request& request) {
  std::string media = request.MediaType();
  if (media != "application/json" && !media.ends_with("+json")) {
    throw ApiError::UnsupportedMediaType(media, {"application/json"});
  }
  if (request.body.empty()) {
    throw ApiError::BadRequest("the request body is empty; send a JSON object");
  }
  // nlohmann rejects invalid UTF-8 in strings with a parse_error (its byte is
  // reported).
  try {
    return nlohmann::json::parse(request.body);
  } catch (const nlohmann::json::parse_error& e) {
    std::string what = e.what();
    ApiError err(
        400, "Bad Request",
        "malformed JSON at byte " + std::to_string(e.byte) + ": " + what);
    err.WithMember("position", e.byte);
    throw err;
  } catch (const nlohmann::json::out_of_range& e) {
    // A number literal beyond the range of a double (1e400): well-formed
    // JSON that no field can hold.
    throw ApiError::BadRequest(std::string("a number in the body is out of "
                                           "range: ") +
                               e.what());
  }
}

namespace {
// Resolves an RFC 6901 pointer without throwing; nullptr when any step is
// missing.
const nlohmann::json* Resolve(const nlohmann::json& root,
                              std::string_view pointer, std::string* failed) {
  const nlohmann::json* node = &root;
  size_t i = 0;
  while (i < pointer.size()) {
    if (pointer[i] != '/') return nullptr;
    size_t j = pointer.find('/', i + 1);
    if (j == std::string_view::npos) j = pointer.size();
    std::string token(pointer.substr(i + 1, j - i - 1));
    for (size_t k; (k = token.find("~1")) != std::string::npos;) {
      token.replace(k, 2, "/");
    }
    for (size_t k; (k = token.find("~0")) != std::string::npos;) {
      token.replace(k, 2, "~");
    }
    if (node->is_object()) {
      auto it = node->find(token);
      if (it == node->end()) return nullptr;
      node = &*it;
    } else if (node->is_array()) {
      char* end = nullptr;
      unsigned long index = std::strtoul(token.c_str(), &end, 10);
      if (token.empty() || *end || index >= node->size()) return nullptr;
      node = &(*node)[index];
    } else {
      if (failed) *failed = std::string(pointer.substr(0, i));
      return nullptr;
    }
    i = j;
  }
  return node;
}
}  // namespace

const nlohmann::json* Validator::Find(std::string_view pointer, bool required) {
  std::string parent_not_container;
  const nlohmann::json* node = Resolve(root_, pointer, &parent_not_container);
  if (!node && required) {
    Error(std::string(pointer), "is required");
  }
  return node;
}

const nlohmann::json* Validator::Object(std::string_view pointer,
                                        bool required) {
  const nlohmann::json* node = Find(pointer, required);
  if (node && !node->is_object()) {
    Error(std::string(pointer),
          "must be an object, got " + std::string(JsonTypeName(*node)));
    return nullptr;
  }
  return node;
}

const nlohmann::json* Validator::Array(std::string_view pointer, bool required,
                                       size_t max_items) {
  const nlohmann::json* node = Find(pointer, required);
  if (!node) return nullptr;
  if (!node->is_array()) {
    Error(std::string(pointer),
          "must be an array, got " + std::string(JsonTypeName(*node)));
    return nullptr;
  }
  if (node->size() > max_items) {
    Error(std::string(pointer),
          "has " + std::to_string(node->size()) + " items; at most " +
              std::to_string(max_items) + " are accepted");
    return nullptr;
  }
  return node;
}

namespace {
std::string Format(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

std::optional<double> Validator::Number(std::string_view pointer,
                                        NumberRule rule, bool required) {
  const nlohmann::json* node = Find(pointer, required);
  if (!node) return std::nullopt;
  if (!node->is_number()) {
    Error(std::string(pointer),
          "must be a number, got " + std::string(JsonTypeName(*node)));
    return std::nullopt;
  }
  double v = node->get<double>();
  std::string p(pointer);
  if (!std::isfinite(v)) {
    Error(p, "must be a finite number");
    return std::nullopt;
  }
  if (rule.integer && v != std::floor(v)) {
    Error(p, "must be a whole number, got " + Format(v));
    return std::nullopt;
  }
  if (rule.exclusive_min && !(v > *rule.exclusive_min)) {
    Error(p, "must be greater than " + Format(*rule.exclusive_min) + ", got " +
                 Format(v));
    return std::nullopt;
  }
  if (rule.min && v < *rule.min) {
    Error(p, "must be at least " + Format(*rule.min) + ", got " + Format(v));
    return std::nullopt;
  }
  if (rule.max && v > *rule.max) {
    Error(p, "must be at most " + Format(*rule.max) + ", got " + Format(v));
    return std::nullopt;
  }
  return v;
}

std::optional<std::string> Validator::String(std::string_view pointer,
                                             bool required, size_t max_length) {
  const nlohmann::json* node = Find(pointer, required);
  if (!node) return std::nullopt;
  if (!node->is_string()) {
    Error(std::string(pointer),
          "must be a string, got " + std::string(JsonTypeName(*node)));
    return std::nullopt;
  }
  const auto& s = node->get_ref<const std::string&>();
  if (s.size() > max_length) {
    Error(std::string(pointer),
          "is longer than " + std::to_string(max_length) + " bytes");
    return std::nullopt;
  }
  return s;
}

std::optional<bool> Validator::Bool(std::string_view pointer, bool required) {
  const nlohmann::json* node = Find(pointer, required);
  if (!node) return std::nullopt;
  if (!node->is_boolean()) {
    Error(std::string(pointer),
          "must be true or false, got " + std::string(JsonTypeName(*node)));
    return std::nullopt;
  }
  return node->get<bool>();
}

std::optional<std::string> Validator::Enum(
    std::string_view pointer, std::initializer_list<std::string_view> choices,
    bool required) {
  auto s = String(pointer, required);
  if (!s) return std::nullopt;
  for (auto c : choices) {
    if (*s == c) return s;
  }
  std::string list;
  for (auto c : choices) list += (list.empty() ? "" : ", ") + std::string(c);
  Error(std::string(pointer), "must be one of " + list + ", got '" + *s + "'");
  return std::nullopt;
}

std::optional<std::vector<double>> Validator::Vector(std::string_view pointer,
                                                     size_t n, bool required) {
  const nlohmann::json* node = Array(pointer, required, n);
  if (!node) return std::nullopt;
  if (node->size() != n) {
    Error(std::string(pointer), "must have exactly " + std::to_string(n) +
                                    " numbers, got " +
                                    std::to_string(node->size()));
    return std::nullopt;
  }
  std::vector<double> out(n);
  bool good = true;
  for (size_t i = 0; i < n; ++i) {
    auto v = Number(std::string(pointer) + "/" + std::to_string(i));
    if (!v) {
      good = false;
    } else {
      out[i] = *v;
    }
  }
  if (!good) return std::nullopt;
  return out;
}

void Validator::RejectUnknown(std::string_view pointer,
                              std::initializer_list<std::string_view> known) {
  const nlohmann::json* node = Resolve(root_, pointer, nullptr);
  if (!node || !node->is_object()) return;
  for (const auto& [key, value] : node->items()) {
    bool found = false;
    for (auto k : known) found = found || key == k;
    if (!found) {
      std::string list;
      for (auto k : known) list += (list.empty() ? "" : ", ") + std::string(k);
      Error(std::string(pointer) + "/" + key,
            "is not a known field here (known: " + list + ")");
    }
  }
}

void Validator::Error(std::string pointer, std::string message) {
  if (errors_.size() < 100) {
    errors_.push_back({std::move(pointer), std::move(message)});
  }
}

void Validator::ThrowIfErrors() const {
  if (!errors_.empty()) throw ApiError::Unprocessable(errors_);
}

namespace {

template <typename Known>
void RejectQueryNotIn(const Request& request, const Known& known,
                      const std::string& why) {
  std::vector<FieldError> errors;
  for (const auto& [name, value] : request.query) {
    bool found = false;
    for (const auto& k : known) found = found || name == k;
    if (found) continue;
    std::string token;
    for (char c : name.substr(0, 64)) {
      if (c == '~') {
        token += "~0";
      } else if (c == '/') {
        token += "~1";
      } else {
        token += c;
      }
    }
    errors.push_back({"/query/" + token, why});
  }
  if (!errors.empty()) throw ApiError::Unprocessable(std::move(errors));
}

}  // namespace

void RejectQuery(const Request& request,
                 std::initializer_list<std::string_view> known,
                 const std::string& why) {
  RejectQueryNotIn(request, known, why);
}

void RejectQuery(const Request& request, const std::vector<std::string>& known,
                 const std::string& why) {
  RejectQueryNotIn(request, known, why);
}

std::optional<double> QueryNumber(const Request& request, std::string_view name,
                                  NumberRule rule) {
  auto raw = request.Query(name);
  if (!raw) return std::nullopt;
  const std::string pointer = "/query/" + std::string(name);
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(raw->c_str(), &end);
  if (raw->empty() || *end != '\0' || errno == ERANGE || !std::isfinite(v)) {
    throw ApiError::Unprocessable(
        pointer, "must be a finite number, got '" + *raw + "'");
  }
  nlohmann::json root = {{"v", v}};
  Validator check(root);
  check.Number("/v", rule);
  if (!check.ok()) {
    throw ApiError::Unprocessable(pointer, check.errors().front().message);
  }
  return v;
}

}  // namespace utcell::api
