#include "engine/planning/cam_import.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>
#include <string>
#include <system_error>

#include "engine/core/errors.h"

namespace utcell::planning {
namespace {

constexpr std::size_t kValuesPerPoint = 6;
// Below this length a normal carries no direction (CAM normals are unit-sized).
constexpr double kMinNormalLength = 1e-6;
constexpr const char* kValueNames[kValuesPerPoint] = {"x",  "y",  "z",
                                                      "tx", "ty", "tz"};

std::string_view Trim(std::string_view s) {
  const auto is_space = [](char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
  };
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool ParseDouble(std::string_view field, double& value) {
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  const char* end = field.data() + field.size();
  const auto [ptr, ec] = std::from_chars(field.data(), end, value);
  return ec == std::errc() && ptr == end;
}

std::string TooManyPointsMessage(std::size_t max_points) {
  return "the trajectory has more than " + std::to_string(max_points) +
         " points, the most accepted in one request; split it into several";
}

// Shared by both inputs: finite, bounded, non-zero normal; normalises it.
// `field()` makes the error's field name only when there is an error.
template <class FieldFn>
CamPoint MakePoint(const double* v, const FieldFn& field) {
  for (std::size_t k = 0; k < kValuesPerPoint; ++k) {
    if (!std::isfinite(v[k])) {
      throw InvalidArgument(field(), std::string("value ") + kValueNames[k] +
                                         " is not a finite number (NaN or "
                                         "infinity); give finite numbers");
    }
    if (std::abs(v[k]) > kMaxCamCoordinateMm) {
      std::ostringstream message;
      message << "value " << kValueNames[k] << " = " << v[k]
              << " is out of range: |value| must not exceed "
              << kMaxCamCoordinateMm << " (positions in mm)";
      throw InvalidArgument(field(), message.str());
    }
  }
  CamPoint point;
  point.p_W = Eigen::Vector3d(v[0], v[1], v[2]);
  const Eigen::Vector3d n(v[3], v[4], v[5]);
  const double length = n.norm();
  if (length < kMinNormalLength) {
    std::ostringstream message;
    message << "the normal (tx, ty, tz) = (" << v[3] << ", " << v[4] << ", "
            << v[5]
            << ") has (nearly) zero length, so it gives no tool axis; give the "
               "surface normal at the point";
    throw InvalidArgument(field(), message.str());
  }
  point.n_W = n / length;
  return point;
}

// Splits `line` (comment and outer spaces removed, not empty) into at most
// kValuesPerPoint + 1 fields. Returns the number of fields found.
std::size_t SplitFields(std::string_view line,
                        std::string_view (&fields)[kValuesPerPoint + 1]) {
  std::size_t count = 0;
  char separator = 0;
  if (line.find(';') != std::string_view::npos) {
    separator = ';';
  } else if (line.find(',') != std::string_view::npos) {
    separator = ',';
  }
  if (separator != 0) {
    while (count <= kValuesPerPoint) {
      const std::size_t at = line.find(separator);
      fields[count++] = Trim(line.substr(0, at));
      if (at == std::string_view::npos) break;
      line.remove_prefix(at + 1);
    }
    return count;
  }
  while (count <= kValuesPerPoint) {
    const std::size_t start = line.find_first_not_of(" \t");
    if (start == std::string_view::npos) break;
    line.remove_prefix(start);
    const std::size_t end = line.find_first_of(" \t");
    fields[count++] = line.substr(0, end);
    if (end == std::string_view::npos) break;
    line.remove_prefix(end);
  }
  return count;
}

}  // namespace

std::vector<CamPoint> ParseCamCsv(std::string_view text,
                                  std::size_t max_points) {
  // Reserve for the lines present, but never more than the cap: the cap bounds
  // memory whatever the input claims.
  const std::size_t line_count =
      static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  std::vector<CamPoint> points;
  points.reserve(std::min(line_count, max_points));

  bool header_allowed = true;
  std::size_t line_number = 0;
  std::string_view rest = text;
  while (!rest.empty()) {
    ++line_number;
    const std::size_t newline = rest.find('\n');
    std::string_view line = rest.substr(0, newline);
    rest.remove_prefix(newline == std::string_view::npos ? rest.size()
                                                         : newline + 1);
    const std::size_t hash = line.find('#');
    if (hash != std::string_view::npos) line = line.substr(0, hash);
    line = Trim(line);
    if (line.empty()) continue;

    std::string_view fields[kValuesPerPoint + 1];
    const std::size_t count = SplitFields(line, fields);
    double values[kValuesPerPoint] = {};
    std::size_t parsed = 0;
    std::size_t first_bad = kValuesPerPoint + 1;
    for (std::size_t k = 0; k < std::min(count, kValuesPerPoint); ++k) {
      if (ParseDouble(fields[k], values[k])) {
        ++parsed;
      } else if (first_bad > k) {
        first_bad = k;
      }
    }
    const auto field = [line_number] {
      return "line " + std::to_string(line_number);
    };
    if (header_allowed && parsed == 0) {
      header_allowed = false;  // a header: no field is a number
      continue;
    }
    header_allowed = false;
    if (count != kValuesPerPoint) {
      std::ostringstream message;
      message << "expected 6 values (x, y, z, tx, ty, tz), found "
              << (count > kValuesPerPoint ? "more than 6"
                                          : std::to_string(count));
      throw InvalidArgument(field(), message.str());
    }
    if (first_bad < kValuesPerPoint) {
      std::ostringstream message;
      message << "value " << kValueNames[first_bad] << " (field "
              << first_bad + 1 << ") '" << fields[first_bad]
              << "' is not a number";
      throw InvalidArgument(field(), message.str());
    }
    if (points.size() == max_points) {
      throw InvalidArgument("points", TooManyPointsMessage(max_points));
    }
    points.push_back(MakePoint(values, field));
  }
  if (points.empty()) {
    throw InvalidArgument("points",
                          "the CSV holds no trajectory point; give lines of "
                          "x, y, z, tx, ty, tz");
  }
  return points;
}

std::vector<CamPoint> CamPointsFromArrays(
    std::span<const std::array<double, 6>> points, std::size_t max_points) {
  if (points.empty()) {
    throw InvalidArgument("points",
                          "the trajectory is empty; give at least one point "
                          "[x, y, z, tx, ty, tz]");
  }
  if (points.size() > max_points) {
    throw InvalidArgument("points", TooManyPointsMessage(max_points));
  }
  std::vector<CamPoint> result(points.size());
  for (std::size_t i = 0; i < points.size(); ++i) {
    result[i] = MakePoint(points[i].data(),
                          [i] { return "points[" + std::to_string(i) + "]"; });
  }
  return result;
}

}  // namespace utcell::planning
