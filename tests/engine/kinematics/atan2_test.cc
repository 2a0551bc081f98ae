#include "engine/kinematics/atan2.h"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>

namespace utcell::kinematics {
namespace {

std::uint64_t Bits(double x) { return std::bit_cast<std::uint64_t>(x); }

// The IK relies on Atan2 giving std::atan2's bits: over random arguments of
// every scale and sign, and the special values.
TEST(Atan2, IsStdAtan2BitForBit) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 1000000; ++n) {
    const double y = std::ldexp(u(rng), n % 100 - 50);
    const double x = std::ldexp(u(rng), (n / 100) % 100 - 50);
    ASSERT_EQ(Bits(Atan2(y, x)), Bits(std::atan2(y, x))) << y << " " << x;
  }
  const double inf = std::numeric_limits<double>::infinity();
  const double special[] = {0.0,
                            -0.0,
                            1.0,
                            -1.0,
                            inf,
                            -inf,
                            std::numeric_limits<double>::denorm_min(),
                            -std::numeric_limits<double>::min(),
                            std::numeric_limits<double>::max(),
                            1e300,
                            -1e-300};
  for (const double y : special) {
    for (const double x : special) {
      EXPECT_EQ(Bits(Atan2(y, x)), Bits(std::atan2(y, x))) << y << " " << x;
    }
  }
  EXPECT_TRUE(std::isnan(Atan2(std::nan(""), 1.0)));
  EXPECT_TRUE(std::isnan(Atan2(1.0, std::nan(""))));
}

}  // namespace
}  // namespace utcell::kinematics
