#include "engine/core/require.h"

#include <gtest/gtest.h>

#include <limits>
#include <string>

namespace utcell {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The field and the message of what `check` throws as InvalidArgument.
template <typename Check>
std::pair<std::string, std::string> Thrown(Check&& check) {
  try {
    check();
  } catch (const InvalidArgument& e) {
    return {e.field(), e.what()};
  }
  ADD_FAILURE() << "no InvalidArgument";
  return {};
}

TEST(RequireTest, PositiveNamesTheFieldAndWritesTheNumberShort) {
  EXPECT_NO_THROW(RequirePositive(0.1, "pitch_mm"));
  const auto [field, message] =
      Thrown([] { RequirePositive(-0.5, "pitch_mm"); });
  EXPECT_EQ(field, "pitch_mm");
  EXPECT_EQ(message, "pitch_mm = -0.5 must be finite and > 0");
  EXPECT_ANY_THROW(RequirePositive(0.0, "x"));
  EXPECT_ANY_THROW(RequirePositive(kNan, "x"));
  EXPECT_ANY_THROW(RequirePositive(kInf, "x"));
}

// The field may carry a prefix that the message leaves out.
TEST(RequireTest, NameDiffersFromField) {
  const auto [field, message] = Thrown([] {
    RequirePositive(0.0, "part.length_mm", " mm; it must be finite and > 0",
                    "length_mm");
  });
  EXPECT_EQ(field, "part.length_mm");
  EXPECT_EQ(message, "length_mm = 0 mm; it must be finite and > 0");
}

TEST(RequireTest, NonNegativeAndFinite) {
  EXPECT_NO_THROW(RequireNonNegative(0.0, "lead_mm"));
  EXPECT_ANY_THROW(RequireNonNegative(-1e-9, "lead_mm"));
  EXPECT_ANY_THROW(RequireNonNegative(kNan, "lead_mm"));
  EXPECT_NO_THROW(RequireFinite(-3.0, "z_mm"));
  EXPECT_EQ(Thrown([] { RequireFinite(kInf, "z_mm"); }).second,
            "z_mm = inf must be finite");
}

TEST(RequireTest, InRangeIncludesItsBoundsAndRejectsNan) {
  EXPECT_NO_THROW(RequireInRange(100.0, 100.0, 400.0, "voltage_v"));
  EXPECT_NO_THROW(RequireInRange(400.0, 100.0, 400.0, "voltage_v"));
  EXPECT_ANY_THROW(RequireInRange(kNan, 100.0, 400.0, "voltage_v"));
  EXPECT_EQ(
      Thrown([] { RequireInRange(500.0, 100.0, 400.0, "voltage_v"); }).second,
      "voltage_v = 500 must lie in [100, 400]");
  EXPECT_EQ(
      Thrown([] { RequireInRange(0.05, 0.1, 100.0, "f_mhz", "MHz"); }).second,
      "f_mhz = 0.05 MHz must lie in [0.1, 100] MHz");
}

TEST(RequireTest, MessagesAreMadeOnlyOnFailure) {
  int made = 0;
  const auto message = [&made] {
    ++made;
    return std::string("the plan has no points");
  };
  Require(true, "plan.points", message);
  EXPECT_EQ(made, 0);
  EXPECT_THROW(Require(false, "plan.points", message), InvalidArgument);
  EXPECT_EQ(made, 1);
  EXPECT_THROW(RequireFeasible(false, "points[3]", message), Infeasible);
}

}  // namespace
}  // namespace utcell
