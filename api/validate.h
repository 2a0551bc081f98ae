#pragma once

#include <initializer_list>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "api/http.h"
#include "api/problem.h"

namespace utcell::api {

/// Parses a JSON request body. Throws ApiError 415 when the media type is not
/// JSON and 400 (with the byte position) when the body is not well-formed JSON
/// or not UTF-8.
nlohmann::json ParseJsonBody(const Request& request);

/// Bounds for a number read by Validator; all optional.
struct NumberRule {
  std::optional<double> min;            ///< value >= min
  std::optional<double> max;            ///< value <= max
  std::optional<double> exclusive_min;  ///< value > exclusive_min
  bool integer = false;                 ///< must be a whole number
};

/// Reads fields out of a JSON request, recording every problem with its JSON
/// Pointer instead of stopping at the first, so one 422 lists all of them.
/// Pointers use the RFC 6901 syntax ("/scan/step_pitch_mm"). Unknown members
/// are reported by RejectUnknown so that a misspelt optional field is not
/// silently ignored.
class Validator {
 public:
  explicit Validator(const nlohmann::json& root) : root_(root) {}

  /// The value at `pointer`, or nullptr (with an error when `required`).
  const nlohmann::json* Find(std::string_view pointer, bool required);
  /// An object at `pointer` (nullptr and an error when absent-but-required or
  /// not one).
  const nlohmann::json* Object(std::string_view pointer, bool required = true);
  /// An array at `pointer`, with at most `max_items` elements.
  const nlohmann::json* Array(std::string_view pointer, bool required = true,
                              size_t max_items = 1000000);
  std::optional<double> Number(std::string_view pointer, NumberRule rule = {},
                               bool required = true);
  std::optional<std::string> String(std::string_view pointer,
                                    bool required = true,
                                    size_t max_length = 1024);
  std::optional<bool> Bool(std::string_view pointer, bool required = true);
  /// A string that must be one of `choices`.
  std::optional<std::string> Enum(
      std::string_view pointer, std::initializer_list<std::string_view> choices,
      bool required = true);
  /// Numbers of an array of exactly `n` numbers at `pointer`.
  std::optional<std::vector<double>> Vector(std::string_view pointer, size_t n,
                                            bool required = true);
  /// Records an error for each member of the object at `pointer` not in
  /// `known`.
  void RejectUnknown(std::string_view pointer,
                     std::initializer_list<std::string_view> known);

  void Error(std::string pointer, std::string message);
  bool ok() const { return errors_.empty(); }
  const std::vector<FieldError>& errors() const { return errors_; }
  /// Throws ApiError 422 listing every recorded error; no-op when there are
  /// none.
  void ThrowIfErrors() const;

 private:
  const nlohmann::json& root_;
  std::vector<FieldError> errors_;
};

/// Throws ApiError 422 naming `/query/NAME` (escaped as a JSON Pointer token,
/// at most 64 bytes of it) for every query parameter of `request` that is not
/// in `known`, with `why` as the message: a misspelt parameter is refused, not
/// silently ignored.
void RejectQuery(const Request& request,
                 std::initializer_list<std::string_view> known,
                 const std::string& why);
void RejectQuery(const Request& request, const std::vector<std::string>& known,
                 const std::string& why);

/// Reads a numeric query parameter; throws 422 naming `/query/NAME` when it is
/// not a finite number inside the rule.
std::optional<double> QueryNumber(const Request& request, std::string_view name,
                                  NumberRule rule = {});

/// JSON type name for messages ("object", "number", ...).
std::string_view JsonTypeName(const nlohmann::json& value);

}  // namespace utcell::api
