#include "engine/kinematics/staubli.h"

#include <gtest/gtest.h>

#include <cmath>

namespace utcell::kinematics {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

void ExpectDeg(const Joints& rad, double j1, double j2, double j3, double j4,
               double j5, double j6, const std::string& what) {
  const double deg[] = {j1, j2, j3, j4, j5, j6};
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(rad[i] / kDeg, deg[i], 1e-12) << what << " J" << i + 1;
  }
}

void ExpectLengths(const OpwModel& m, double a1, double a2, double b, double c1,
                   double c2, double c3, double c4) {
  EXPECT_EQ(m.a1_mm, a1) << m.name;
  EXPECT_EQ(m.a2_mm, a2) << m.name;
  EXPECT_EQ(m.b_mm, b) << m.name;
  EXPECT_EQ(m.c1_mm, c1) << m.name;
  EXPECT_EQ(m.c2_mm, c2) << m.name;
  EXPECT_EQ(m.c3_mm, c3) << m.name;
  EXPECT_EQ(m.c4_mm, c4) << m.name;
  EXPECT_EQ(m.offset_rad, Joints::Zero()) << m.name;
  EXPECT_EQ(m.sign, Joints::Ones()) << m.name;
}

// robots.md §1, OPW table.
TEST(Staubli, ParametersMatchTheReferenceTable) {
  ExpectLengths(Rx160(), 150, 0, 0, 550, 825, 625, 110);
  ExpectLengths(Rx160L(), 150, 0, 0, 550, 825, 925, 110);
  ExpectLengths(Tx90Xl(), 50, 0, 50, 478, 650, 650, 100);
  ExpectLengths(Tx90L(), 50, 0, 50, 478, 500, 550, 100);
  ExpectLengths(Tx90(), 50, 0, 50, 478, 425, 425, 100);
  EXPECT_EQ(Rx160().name, "RX160");
  EXPECT_EQ(Rx160L().name, "RX160L");
  EXPECT_EQ(Tx90Xl().name, "TX90XL");
  EXPECT_EQ(Tx90L().name, "TX90L");
  EXPECT_EQ(Tx90().name, "TX90");
}

// robots.md §1, limits and speeds table; the L/plain variants reuse their
// family's.
TEST(Staubli, LimitsAndSpeedsMatchTheReferenceTable) {
  for (const OpwModel& m : {Rx160(), Rx160L()}) {
    ExpectDeg(m.q_min_rad, -160, -137.5, -150, -270, -105, -270,
              m.name + " min");
    ExpectDeg(m.q_max_rad, 160, 137.5, 150, 270, 120, 270, m.name + " max");
    ExpectDeg(m.max_speed_rad_per_s, 200, 200, 255, 315, 360, 870,
              m.name + " speed");
  }
  for (const OpwModel& m : {Tx90Xl(), Tx90L(), Tx90()}) {
    ExpectDeg(m.q_min_rad, -180, -130, -145, -270, -115, -270, m.name + " min");
    ExpectDeg(m.q_max_rad, 180, 147.5, 145, 270, 140, 270, m.name + " max");
    ExpectDeg(m.max_speed_rad_per_s, 400, 350, 410, 540, 475, 760,
              m.name + " speed");
  }
}

TEST(Staubli, PresetsValidate) {
  for (const OpwModel& m : {Rx160(), Rx160L(), Tx90Xl(), Tx90L(), Tx90()}) {
    EXPECT_NO_THROW(ValidateModel(m)) << m.name;
  }
}

// At q = 0 the arm stands straight up: the flange at (a1, b, c1 + c2 + c3 +
// c4).
TEST(Staubli, ZeroPoseFlangeHeights) {
  const struct {
    OpwModel m;
    Eigen::Vector3d p;
  } cases[] = {{Rx160(), {150, 0, 2110}},
               {Rx160L(), {150, 0, 2410}},
               {Tx90Xl(), {50, 50, 1878}},
               {Tx90L(), {50, 50, 1628}},
               {Tx90(), {50, 50, 1428}}};
  for (const auto& c : cases) {
    const Eigen::Isometry3d X = ForwardKinematics(c.m, Joints::Zero());
    EXPECT_LE((X.translation() - c.p).norm(), 1e-12) << c.m.name;
  }
}

// A hand-checked pose: RX160 with q2 = 90° lays the arm forward horizontally,
// the flange then points along +x at height c1 with reach a1 + c2 + c3 + c4.
TEST(Staubli, Rx160ArmHorizontal) {
  Joints q = Joints::Zero();
  q[1] = 90 * kDeg;
  const Eigen::Isometry3d X = ForwardKinematics(Rx160(), q);
  EXPECT_LE(
      (X.translation() - Eigen::Vector3d(150 + 825 + 625 + 110, 0, 550)).norm(),
      1e-9);
  EXPECT_LE((X.linear().col(2) - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  // q1 = 90° swings the same arm to +y.
  q[0] = 90 * kDeg;
  EXPECT_LE((ForwardKinematics(Rx160(), q).translation() -
             Eigen::Vector3d(0, 1710, 550))
                .norm(),
            1e-9);
}

}  // namespace
}  // namespace utcell::kinematics
