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

// The IK's two acos take a cosine clamped into [−1, 1] (or a NaN): Acos gives
// std::acos's bits there, over random arguments near 0 and near ±1 (where
// acos is steepest) and the special values.
TEST(Acos, IsStdAcosBitForBit) {
  std::mt19937_64 rng(43);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 1000000; ++n) {
    double x = u(rng);
    if (n % 3 == 1)
      x = std::copysign(1.0 - std::ldexp(std::abs(x), -(n % 60)), x);
    if (n % 3 == 2) x = std::ldexp(x, -(n % 1000));
    ASSERT_EQ(Bits(Acos(x)), Bits(std::acos(x))) << x;
  }
  const double special[] = {0.0,
                            -0.0,
                            1.0,
                            -1.0,
                            0.5,
                            -0.5,
                            std::nextafter(1.0, 0.0),
                            std::nextafter(-1.0, 0.0),
                            std::numeric_limits<double>::denorm_min(),
                            -std::numeric_limits<double>::min()};
  for (const double x : special) {
    EXPECT_EQ(Bits(Acos(x)), Bits(std::acos(x))) << x;
  }
  EXPECT_TRUE(std::isnan(Acos(std::nan(""))));
  EXPECT_TRUE(std::isnan(Acos(1.5)));
}

}  // namespace
}  // namespace utcell::kinematics
