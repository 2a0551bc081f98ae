#pragma once

#include <stdexcept>
#include <string>
#include <utility>

namespace utcell {

/// The engine's typed errors. Engine functions check their preconditions and
/// throw one of these; api/ maps them to problem+json in one place
/// (InvalidArgument and Infeasible → 422). Messages name the offending value
/// and, where one exists, what to do instead. `field` names the offending input
/// (a parameter or member name such as "step_pitch_mm" or "points[12]"); api/
/// turns it into a JSON Pointer.
class InvalidArgument : public std::invalid_argument {
 public:
  InvalidArgument(std::string field, const std::string& message)
      : std::invalid_argument(message), field_(std::move(field)) {}
  explicit InvalidArgument(const std::string& message)
      : std::invalid_argument(message) {}
  /// The offending input, empty when the error is not about one field.
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

/// Valid input that cannot be carried out: out of reach, a collision, a limit
/// exceeded.
class Infeasible : public std::runtime_error {
 public:
  Infeasible(std::string field, const std::string& message)
      : std::runtime_error(message), field_(std::move(field)) {}
  explicit Infeasible(const std::string& message)
      : std::runtime_error(message) {}
  const std::string& field() const noexcept { return field_; }

 private:
  std::string field_;
};

}  // namespace utcell
