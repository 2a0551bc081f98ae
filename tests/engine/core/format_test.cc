#include "engine/core/format.h"

#include <gtest/gtest.h>

#include <limits>

namespace utcell {
namespace {

// Messages show numbers as a person writes them, not std::to_string's six
// fixed decimals.
TEST(FormatNumberTest, ShortestDecimal) {
  EXPECT_EQ(FormatNumber(0.1), "0.1");
  EXPECT_EQ(FormatNumber(500.0), "500");
  EXPECT_EQ(FormatNumber(-2.5), "-2.5");
  EXPECT_EQ(FormatNumber(1e-7), "1e-07");
}

// The shortest form still reads back as the same double.
TEST(FormatNumberTest, RoundTrips) {
  for (const double x : {0.1, 1.0 / 3.0, 123456.789, 1e-7, 6.02e23}) {
    EXPECT_EQ(std::stod(FormatNumber(x)), x) << FormatNumber(x);
  }
}

TEST(FormatNumberTest, ZeroHasNoSign) {
  EXPECT_EQ(FormatNumber(0.0), "0");
  EXPECT_EQ(FormatNumber(-0.0), "0");
}

TEST(FormatNumberTest, NonFinite) {
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(FormatNumber(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(FormatNumber(-std::numeric_limits<double>::infinity()), "-inf");
}

}  // namespace
}  // namespace utcell
