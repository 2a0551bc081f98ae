#pragma once

#include <charconv>
#include <cmath>
#include <string>

namespace utcell {

/// `x` as a person writes it in a message: the shortest decimal that reads
/// back as `x` ("0.1", "500", "2.5e-07"), where std::to_string prints six
/// fixed decimals ("0.100000", "500.000000"). "nan", "inf" and "-inf" for
/// the non-finite values. Never throws (but std::bad_alloc).
inline std::string FormatNumber(double x) {
  if (std::isnan(x)) return "nan";
  if (std::isinf(x)) return x > 0 ? "inf" : "-inf";
  if (x == 0.0) return "0";  // also -0.0
  char buffer[32];
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, x);
  if (ec != std::errc()) return std::to_string(x);
  return std::string(buffer, end);
}

}  // namespace utcell
