#include "engine/geometry/euler.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "engine/geometry/frames.h"

namespace utcell::geometry {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

double MaxAbsDiff(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

// Eq. 15, first line: the product of the elementary rotations.
TEST(EulerTest, Eq15IsProductRxRyRz) {
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int i = 0; i < 500; ++i) {
    const EulerXyz e{angle(rng), angle(rng), angle(rng)};
    const Eigen::Matrix3d product =
        (Eigen::AngleAxisd(e.alpha_rad, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(e.beta_rad, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(e.gamma_rad, Eigen::Vector3d::UnitZ()))
            .toRotationMatrix();
    EXPECT_LT(MaxAbsDiff(RotationFromEulerXyz(e), product), 1e-15);
  }
}

TEST(EulerTest, Eq15ElementaryRotations) {
  const double a = 0.3;
  Eigen::Matrix3d Rx;
  Rx << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  Eigen::Matrix3d Ry;
  Ry << std::cos(a), 0, std::sin(a), 0, 1, 0, -std::sin(a), 0, std::cos(a);
  Eigen::Matrix3d Rz;
  Rz << std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a), 0, 0, 0, 1;
  EXPECT_LT(MaxAbsDiff(RotationFromEulerXyz({a, 0, 0}), Rx), 1e-16);
  EXPECT_LT(MaxAbsDiff(RotationFromEulerXyz({0, a, 0}), Ry), 1e-16);
  EXPECT_LT(MaxAbsDiff(RotationFromEulerXyz({0, 0, a}), Rz), 1e-16);
}

// Eq. 16–19: the angles of a random rotation rebuild it; β from the positive
// root.
TEST(EulerTest, RoundTripRandomRotations) {
  std::mt19937_64 rng(11);
  for (int i = 0; i < 100000; ++i) {
    const Eigen::Matrix3d R = RandomRotation(rng);
    const EulerXyz e = EulerXyzFromRotation(R);
    ASSERT_LT(MaxAbsDiff(RotationFromEulerXyz(e), R), 1e-12) << "case " << i;
    ASSERT_GE(e.beta_rad, -kPi / 2);
    ASSERT_LE(e.beta_rad, kPi / 2);
    ASSERT_GT(e.alpha_rad, -kPi - 1e-15);
    ASSERT_LE(e.alpha_rad, kPi);
    ASSERT_GT(e.gamma_rad, -kPi - 1e-15);
    ASSERT_LE(e.gamma_rad, kPi);
  }
}

TEST(EulerTest, RoundTripAnglesWithBetaInOpenRange) {
  std::mt19937_64 rng(12);
  std::uniform_real_distribution<double> angle(-kPi + 1e-6, kPi - 1e-6);
  std::uniform_real_distribution<double> beta(-kPi / 2 + 1e-3, kPi / 2 - 1e-3);
  for (int i = 0; i < 10000; ++i) {
    const EulerXyz e{angle(rng), beta(rng), angle(rng)};
    const EulerXyz back = EulerXyzFromRotation(RotationFromEulerXyz(e));
    ASSERT_NEAR(back.alpha_rad, e.alpha_rad, 1e-10);
    ASSERT_NEAR(back.beta_rad, e.beta_rad, 1e-12);
    ASSERT_NEAR(back.gamma_rad, e.gamma_rad, 1e-10);
  }
}

// Eq. 17–19 written out on the matrix entries.
TEST(EulerTest, Eq17To19OnMatrixEntries) {
  std::mt19937_64 rng(13);
  for (int i = 0; i < 1000; ++i) {
    const Eigen::Matrix3d R = RandomRotation(rng);
    const EulerXyz e = EulerXyzFromRotation(R);
    // Eq. 18: cos β = √(r23² + r33²) = √(ty² + tz²).
    EXPECT_NEAR(std::cos(e.beta_rad), std::hypot(R(1, 2), R(2, 2)), 1e-12);
    EXPECT_NEAR(e.alpha_rad, std::atan2(-R(1, 2), R(2, 2)), 1e-12);
    EXPECT_NEAR(e.beta_rad, std::atan2(R(0, 2), std::hypot(R(1, 2), R(2, 2))),
                1e-12);
    // Eq. 19's γ with r12 (the paper prints −r21, a typo: r12 = −cβ·sγ).
    const double gamma_eq19 = std::atan2(-R(0, 1), R(0, 0));
    EXPECT_NEAR(std::remainder(e.gamma_rad - gamma_eq19, 2 * kPi), 0.0, 1e-10);
  }
  // The typo as printed gives a different angle in general.
  const Eigen::Matrix3d R = RotationFromEulerXyz({0.4, 0.2, 0.7});
  EXPECT_GT(std::abs(std::atan2(-R(1, 0), R(0, 0)) - 0.7), 0.1);
}

// Eq. 20–21: β = ±90°, only α + γ (β = +90°) or γ − α (β = −90°) is defined.
TEST(EulerTest, Eq20And21SingularBranch) {
  std::mt19937_64 rng(14);
  std::uniform_real_distribution<double> angle(-kPi / 2, kPi / 2);
  for (int i = 0; i < 1000; ++i) {
    const double a = angle(rng), g = angle(rng);
    const Eigen::Matrix3d up = RotationFromEulerXyz({a, kPi / 2, g});
    // Eq. 20 (β = +90°).
    Eigen::Matrix3d eq20;
    eq20 << 0, 0, 1, std::sin(a + g), std::cos(a + g), 0, -std::cos(a + g),
        std::sin(a + g), 0;
    EXPECT_LT(MaxAbsDiff(up, eq20), 1e-15);
    // Force the exact zeros a CAM normal (1, 0, 0) produces.
    Eigen::Matrix3d exact = eq20;
    EXPECT_TRUE(IsEulerXyzSingular(exact));
    const EulerXyz e = EulerXyzFromRotation(exact);
    EXPECT_EQ(e.alpha_rad, 0.0);  // Eq. 21
    EXPECT_DOUBLE_EQ(e.beta_rad, kPi / 2);
    EXPECT_NEAR(e.gamma_rad, std::atan2(exact(1, 0), exact(1, 1)), 1e-15);
    EXPECT_NEAR(std::remainder(e.gamma_rad - (a + g), 2 * kPi), 0.0, 1e-12);
    EXPECT_LT(MaxAbsDiff(RotationFromEulerXyz(e), exact), 1e-15);

    Eigen::Matrix3d down = RotationFromEulerXyz({a, -kPi / 2, g});
    down(0, 0) = down(0, 1) = down(1, 2) = down(2, 2) = 0.0;
    down(0, 2) = -1.0;
    const EulerXyz f = EulerXyzFromRotation(down);
    EXPECT_EQ(f.alpha_rad, 0.0);
    EXPECT_DOUBLE_EQ(f.beta_rad, -kPi / 2);
    EXPECT_NEAR(std::remainder(f.gamma_rad - (g - a), 2 * kPi), 0.0, 1e-12);
    EXPECT_LT(MaxAbsDiff(RotationFromEulerXyz(f), down), 1e-15);
  }
}

// Approaching gimbal lock the angles stay finite and still rebuild R.
TEST(EulerTest, NearSingularityNoNanAndRoundTrip) {
  std::mt19937_64 rng(15);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (const double offset :
       {1e-3, 1e-6, 1e-9, 1e-11, 1e-12, 1e-13, 1e-15, 1e-16, 0.0}) {
    for (const double sign : {1.0, -1.0}) {
      for (int i = 0; i < 200; ++i) {
        const EulerXyz in{angle(rng), sign * (kPi / 2 - offset), angle(rng)};
        const Eigen::Matrix3d R = RotationFromEulerXyz(in);
        const EulerXyz e = EulerXyzFromRotation(R);
        ASSERT_TRUE(std::isfinite(e.alpha_rad) && std::isfinite(e.beta_rad) &&
                    std::isfinite(e.gamma_rad));
        ASSERT_LT(MaxAbsDiff(RotationFromEulerXyz(e), R), 1e-12)
            << "offset " << offset;
        ASSERT_NEAR(std::abs(e.beta_rad), kPi / 2 - offset, 1e-7);
      }
    }
  }
}

TEST(EulerTest, EntryRoundedAboveOneGivesNoNan) {
  Eigen::Matrix3d R;
  R << 0, 0, 1 + 4e-16, 0, 1, 0, -1 - 4e-16, 0, 0;
  const EulerXyz e = EulerXyzFromRotation(R);
  EXPECT_TRUE(std::isfinite(e.alpha_rad));
  EXPECT_NEAR(e.beta_rad, kPi / 2, 1e-15);
  EXPECT_NEAR(e.gamma_rad, 0.0, 1e-15);
}

TEST(EulerTest, IdentityAndKnownTool) {
  const EulerXyz zero = EulerXyzFromRotation(Eigen::Matrix3d::Identity());
  EXPECT_EQ(zero.alpha_rad, 0.0);
  EXPECT_EQ(zero.beta_rad, 0.0);
  EXPECT_EQ(zero.gamma_rad, 0.0);
  // Tool pointing down −Z of W, X along +X of W: a half turn about X.
  Eigen::Matrix3d down;
  down << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  const EulerXyz e = EulerXyzFromRotation(down);
  EXPECT_NEAR(std::abs(e.alpha_rad), kPi, 1e-15);
  EXPECT_NEAR(e.beta_rad, 0.0, 1e-15);
  EXPECT_NEAR(e.gamma_rad, 0.0, 1e-15);
}

}  // namespace
}  // namespace utcell::geometry
