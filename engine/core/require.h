#pragma once

// The engine's one precondition idiom (DESIGN.md, "Errors"): a check that
// passes costs a comparison and no string; one that fails throws the typed
// error with a message that names the field and its value, the number written
// as a person writes it (FormatNumber: "0.1", not "0.100000").
//
// Each message reads "<name> = <value><says>", `says` continuing the sentence
// (" must be finite and > 0", " mm must be a finite length >= 0"); `name`
// defaults to `field`, and differs where the field carries a prefix the
// message does not ("part.length_mm" → "length_mm = 0 ...").

#include <cmath>
#include <string>
#include <string_view>
#include <utility>

#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell {

/// "<name> = <value><says>", the value as FormatNumber writes it.
inline std::string ValueMessage(std::string_view name, double value,
                                std::string_view says) {
  std::string message(name);
  message += " = ";
  message += FormatNumber(value);
  message += says;
  return message;
}

/// Throws InvalidArgument(field, "<name> = <value><says>"); `name` empty:
/// the field's.
[[noreturn]] inline void ThrowInvalidValue(std::string_view field, double value,
                                           std::string_view says,
                                           std::string_view name = {}) {
  throw InvalidArgument(std::string(field),
                        ValueMessage(name.empty() ? field : name, value, says));
}

/// Checks that `value` is finite (not NaN, not ±inf). Throws InvalidArgument
/// (field, "<name> = <value><says>") otherwise.
inline void RequireFinite(double value, std::string_view field,
                          std::string_view says = " must be finite",
                          std::string_view name = {}) {
  if (!std::isfinite(value)) ThrowInvalidValue(field, value, says, name);
}

/// Checks that `value` is finite and > 0 (NaN fails). Throws InvalidArgument
/// (field, "<name> = <value><says>") otherwise.
inline void RequirePositive(double value, std::string_view field,
                            std::string_view says = " must be finite and > 0",
                            std::string_view name = {}) {
  if (!(std::isfinite(value) && value > 0.0)) {
    ThrowInvalidValue(field, value, says, name);
  }
}

/// Checks that `value` is finite and >= 0 (NaN fails). Throws InvalidArgument
/// (field, "<name> = <value><says>") otherwise.
inline void RequireNonNegative(
    double value, std::string_view field,
    std::string_view says = " must be finite and >= 0",
    std::string_view name = {}) {
  if (!(std::isfinite(value) && value >= 0.0)) {
    ThrowInvalidValue(field, value, says, name);
  }
}

/// Checks that lo <= value <= hi (NaN fails; ±inf passes only an infinite
/// bound). Throws InvalidArgument(field, "<field> = <value>[ <unit>] must lie
/// in [<lo>, <hi>][ <unit>]") otherwise. Integers convert exactly (|n| < 2⁵³)
/// and print without a decimal point.
inline void RequireInRange(double value, double lo, double hi,
                           std::string_view field, std::string_view unit = {}) {
  if (value >= lo && value <= hi) return;
  // Appended piece by piece: GCC 12 misreads `" " + std::string(unit)` as an
  // overflow (-Wstringop-overflow) once inlined.
  std::string says;
  if (!unit.empty()) says.append(" ").append(unit);
  says.append(" must lie in [").append(FormatNumber(lo)).append(", ");
  says.append(FormatNumber(hi)).append("]");
  if (!unit.empty()) says.append(" ").append(unit);
  ThrowInvalidValue(field, value, says);
}

/// Checks a condition that is not about one number. Throws
/// InvalidArgument(field, make_message()) unless `ok`; the message is made
/// only then, so a check inside a per-point loop allocates nothing.
template <typename MakeMessage>
void Require(bool ok, std::string_view field, MakeMessage&& make_message) {
  if (!ok) {
    throw InvalidArgument(std::string(field),
                          std::forward<MakeMessage>(make_message)());
  }
}

/// Checks that valid input can be carried out (reach, limits, collisions).
/// Throws Infeasible(field, make_message()) unless `ok`.
template <typename MakeMessage>
void RequireFeasible(bool ok, std::string_view field,
                     MakeMessage&& make_message) {
  if (!ok) {
    throw Infeasible(std::string(field),
                     std::forward<MakeMessage>(make_message)());
  }
}

}  // namespace utcell
