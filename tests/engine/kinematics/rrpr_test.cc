#include "engine/kinematics/rrpr.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>

#include "engine/core/errors.h"

namespace utcell::kinematics {
namespace {

RrprModel TestModel() {
  RrprModel m;
  m.design = {.a1_mm = 420.0,
              .a4_mm = 60.0,
              .xk_mm = 15.0,
              .yk_mm = 80.0,
              .zk_mm = 35.0,
              .phik_rad = 0.2};
  return m;
}

RrprJoints RandomQ(std::mt19937& rng) {
  std::uniform_real_distribution<double> ang(-3.0, 3.0);
  std::uniform_real_distribution<double> len(50.0, 900.0);
  return {ang(rng), ang(rng), len(rng), ang(rng)};
}

Eigen::Matrix4d NumericJacobian(const RrprModel& m, const RrprJoints& q) {
  Eigen::Matrix4d j;
  for (int k = 0; k < 4; ++k) {
    const double h = k == 2 ? 1e-4 : 1e-7;
    RrprJoints qp = q, qm = q;
    qp(k) += h;
    qm(k) -= h;
    j.col(k) = (RrprForward(m, qp) - RrprForward(m, qm)) / (2.0 * h);
  }
  return j;
}

// The seed's direct model Eq. 1–3 transcribed literally, with the one
// correction of Eq. 3 (its first sine factor is a cosine).
RrprTask SeedForward(const RrprDesign& d, const RrprJoints& q) {
  const double c1 = std::cos(q(0)), s1 = std::sin(q(0));
  const double c2 = std::cos(q(1)), s2 = std::sin(q(1));
  const double c4 = std::cos(q(3)), s4 = std::sin(q(3));
  const double a = d.xk_mm + d.a4_mm;
  const double inner = ((-d.yk_mm * c4 + (-a) * s4) + q(2));
  const double u = a * c4 - s4 * d.yk_mm;
  const double x = (inner * s2 + u * c2 + d.a1_mm) * c1 - s1 * d.zk_mm;
  const double y = (inner * s2 + u * c2 + d.a1_mm) * s1 + c1 * d.zk_mm;
  const double z = inner * c2 - u * s2;
  return {x, y, z, q(1) + q(3) + d.phik_rad};
}

TEST(RrprTest, ForwardMatchesSeedEquations1To4) {
  const RrprModel m = TestModel();
  std::mt19937 rng(11);
  for (int i = 0; i < 500; ++i) {
    const RrprJoints q = RandomQ(rng);
    EXPECT_LT((RrprForward(m, q) - SeedForward(m.design, q)).norm(), 1e-9);
  }
}

TEST(RrprTest, ForwardInverseForwardRoundTripOnAllFourBranches) {
  const RrprModel m = TestModel();
  std::mt19937 rng(12);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const RrprJoints q = RandomQ(rng);
    const RrprTask x = RrprForward(m, q);
    for (const RrprIkResult& r : RrprInverseAll(m, x)) {
      ASSERT_EQ(r.status, RrprIkResult::Status::kOk);
      const RrprTask x2 = RrprForward(m, r.q);
      EXPECT_LT((x2.head<3>() - x.head<3>()).norm(), 1e-8);
      EXPECT_NEAR(std::remainder(x2(3) - x(3), 2 * M_PI), 0.0, 1e-12);
      ++checked;
    }
    // The physical branch recovers q itself when ρ > 0 and d3 > 0.
    if (RrprRho(m, q) > 0.0) {
      const RrprJoints qi = RrprInverseOrThrow(m, x, "target");
      EXPECT_NEAR(std::remainder(qi(0) - q(0), 2 * M_PI), 0.0, 1e-9);
      EXPECT_NEAR(std::remainder(qi(1) - q(1), 2 * M_PI), 0.0, 1e-9);
      EXPECT_NEAR(qi(2), q(2), 1e-8);
      EXPECT_NEAR(std::remainder(qi(3) - q(3), 2 * M_PI), 0.0, 1e-9);
    }
  }
  EXPECT_EQ(checked, 8000);
}

TEST(RrprTest, UnreachableInsideZkCylinderIsReportedNotNaN) {
  const RrprModel m = TestModel();  // zk = 35 mm
  const RrprTask x{10.0, 20.0, -300.0, 0.5};
  EXPECT_EQ(RrprInverse(m, x).status, RrprIkResult::Status::kUnreachable);
  try {
    RrprInverseOrThrow(m, x, "points[7]");
    FAIL() << "expected Infeasible";
  } catch (const utcell::Infeasible& e) {
    EXPECT_EQ(e.field(), "points[7]");
    EXPECT_NE(std::string(e.what()).find("X 10 mm"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("unreachable"), std::string::npos);
  }
}

TEST(RrprTest, AnalyticJacobianMatchesFiniteDifferences) {
  const RrprModel m = TestModel();
  std::mt19937 rng(13);
  for (int i = 0; i < 500; ++i) {
    const RrprJoints q = RandomQ(rng);
    const Eigen::Matrix4d ja = RrprJacobian(m, q);
    const Eigen::Matrix4d jn = NumericJacobian(m, q);
    EXPECT_LT((ja - jn).cwiseAbs().maxCoeff(), 1e-5) << ja << "\n\n" << jn;
  }
}

// Eq. 11 as printed in the seed (with j24's duplicated tail dropped).
TEST(RrprTest, JacobianMatchesSeedEquation11) {
  const RrprModel m = TestModel();
  const RrprDesign& d = m.design;
  std::mt19937 rng(14);
  for (int i = 0; i < 200; ++i) {
    const RrprJoints q = RandomQ(rng);
    const double t1 = q(0), t2 = q(1), d3 = q(2), t4 = q(3);
    const double a4 = d.a4_mm, xk = d.xk_mm, yk = d.yk_mm, zk = d.zk_mm,
                 a1 = d.a1_mm;
    const double t124 = t1 + t2 + t4, b124 = t1 - t2 - t4, t12 = t1 + t2,
                 b12 = t1 - t2, t24 = t2 + t4;
    using std::cos;
    using std::sin;
    Eigen::Matrix4d js;
    js(0, 0) = 0.5 * (-d3 * cos(b12) + d3 * cos(t12) - a4 * sin(t124) -
                      a4 * sin(b124) - xk * sin(t124) - xk * sin(b124) +
                      yk * cos(b124) - yk * cos(t124)) -
               cos(t1) * zk - sin(t1) * a1;
    js(0, 1) = 0.5 * (-a4 * sin(t124) + a4 * sin(b124) + d3 * cos(b12) +
                      d3 * cos(t12) - yk * cos(b124) - yk * cos(t124) -
                      xk * sin(t124) + xk * sin(b124));
    js(0, 2) = 0.5 * (sin(t12) - sin(b12));
    js(0, 3) = 0.5 * (-a4 * sin(t124) + a4 * sin(b124) - yk * cos(b124) -
                      yk * cos(t124) - xk * sin(t124) + xk * sin(b124));
    js(1, 0) = 0.5 * (d3 * sin(t12) - d3 * sin(b12) + a4 * cos(b124) +
                      a4 * cos(t124) - yk * sin(t124) + yk * sin(b124) +
                      xk * cos(b124) + xk * cos(t124)) +
               cos(t1) * a1 - sin(t1) * zk;
    js(1, 1) = 0.5 * (-a4 * cos(b124) + a4 * cos(t124) + d3 * sin(t12) +
                      d3 * sin(b12) - yk * sin(t124) - yk * sin(b124) -
                      xk * cos(b124) + xk * cos(t124));
    js(1, 2) = 0.5 * (cos(b12) - cos(t12));
    js(1, 3) = 0.5 * (-a4 * cos(b124) + a4 * cos(t124) - yk * sin(t124) -
                      yk * sin(b124) - xk * cos(b124) + xk * cos(t124));
    js(2, 0) = 0.0;
    js(2, 1) = yk * sin(t24) - xk * cos(t24) - a4 * cos(t24) - sin(t2) * d3;
    js(2, 2) = cos(t2);
    js(2, 3) = -a4 * cos(t24) - xk * cos(t24) + yk * sin(t24);
    js.row(3) << 0.0, 1.0, 0.0, 1.0;
    EXPECT_LT((RrprJacobian(m, q) - js).cwiseAbs().maxCoeff(), 1e-9);
  }
}

TEST(RrprTest, DeterminantIsMinusRhoTimesD3) {
  const RrprModel m = TestModel();
  std::mt19937 rng(15);
  for (int i = 0; i < 500; ++i) {
    const RrprJoints q = RandomQ(rng);
    const double det = RrprJacobian(m, q).determinant();
    EXPECT_NEAR(det, RrprJacobianDeterminant(m, q),
                1e-9 * (1.0 + std::abs(det)));
  }
}

TEST(RrprTest, DeterminantVanishesExactlyOnBothVarieties) {
  const RrprModel m = TestModel();
  std::mt19937 rng(16);
  std::uniform_real_distribution<double> ang(-3.0, 3.0);
  for (int i = 0; i < 300; ++i) {
    const double t1 = ang(rng), t2 = ang(rng), t4 = ang(rng);
    if (std::abs(std::sin(t2)) < 0.05) continue;
    // Type 1 (Eq. 15): the arm on the θ1 axis; the point on the cylinder (Eq.
    // 17) at the Z of the seed's type-1 formula.
    const double d3 = RrprType1SingularD3(m, t2, t4);
    const RrprJoints q1{t1, t2, d3, t4};
    const Eigen::Matrix4d j1 = RrprJacobian(m, q1);
    EXPECT_NEAR(j1.determinant() / j1.norm(), 0.0, 1e-9);
    const RrprTask x1 = RrprForward(m, q1);
    const double zk = m.design.zk_mm;
    EXPECT_NEAR(x1(0), -std::sin(t1) * zk, 1e-9);
    EXPECT_NEAR(x1(1), std::cos(t1) * zk, 1e-9);
    const double a = m.design.xk_mm + m.design.a4_mm, yk = m.design.yk_mm;
    const double z_seed = -(a * std::cos(t4) - std::sin(t4) * yk +
                            m.design.a1_mm * std::cos(t2)) /
                          std::sin(t2);
    EXPECT_NEAR(x1(2), z_seed, 1e-7);
    EXPECT_NEAR(RrprSingularityDistances(m, q1).type1_task_mm, 0.0, 1e-9);
    // Type 2 (Eq. 16): d3 = 0; the point on the circle of Eq. 18.
    const RrprJoints q2{t1, t2, 0.0, t4};
    EXPECT_EQ(RrprJacobianDeterminant(m, q2), 0.0);
    const Eigen::Matrix4d j2 = RrprJacobian(m, q2);
    EXPECT_NEAR(j2.determinant() / j2.norm(), 0.0, 1e-9);
    const RrprTask x2 = RrprForward(m, q2);
    const double p = x2(3) - m.design.phik_rad;
    const double c = std::cos(p), s = std::sin(p), a1 = m.design.a1_mm;
    const double r_seed = (a + yk) * (a - yk) * c * c +
                          2 * a * (-yk * s + a1) * c + zk * zk -
                          2 * yk * s * a1 + yk * yk + a1 * a1;
    EXPECT_NEAR(x2(0) * x2(0) + x2(1) * x2(1), r_seed, 1e-7);
    EXPECT_NEAR(x2(2), -m.design.a4_mm * s - yk * c - m.design.xk_mm * s, 1e-9);
    EXPECT_NEAR(RrprSingularityDistances(m, q2).type2_task_mm, 0.0, 1e-9);
  }
}

TEST(RrprTest, SingularInverseAndVelocityAreReported) {
  const RrprModel m = TestModel();
  const RrprJoints q{0.3, 1.0, 0.0, -0.4};
  const RrprTask x = RrprForward(m, q);
  EXPECT_EQ(RrprInverse(m, x).status, RrprIkResult::Status::kSingular);
  EXPECT_THROW(RrprInverseOrThrow(m, x, "p"), utcell::Infeasible);
  EXPECT_THROW(RrprJointVelocity(m, q, RrprTask::Ones(), "p"),
               utcell::Infeasible);
}

TEST(RrprTest, JacobianDotMatchesFiniteDifferenceOfJacobian) {
  const RrprModel m = TestModel();
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> vel(-2.0, 2.0);
  for (int i = 0; i < 300; ++i) {
    const RrprJoints q = RandomQ(rng);
    const RrprJoints qd{vel(rng), vel(rng), 100.0 * vel(rng), vel(rng)};
    const double h = 1e-6;
    const Eigen::Matrix4d jn =
        (RrprJacobian(m, q + h * qd) - RrprJacobian(m, q - h * qd)) / (2 * h);
    EXPECT_LT((RrprJacobianDot(m, q, qd) - jn).cwiseAbs().maxCoeff(), 1e-4);
  }
}

TEST(RrprTest, InstantaneousKinematicsMatchFiniteDifferencesOfAPath) {
  const RrprModel m = TestModel();
  // q(t) = q0 + t·v + t²·w/2, so Q̇ = v + t·w and Q̈ = w.
  const RrprJoints q0{0.4, 1.9, 400.0, -0.7};
  const RrprJoints v{0.3, -0.2, 50.0, 0.5};
  const RrprJoints w{-0.1, 0.4, -30.0, 0.2};
  auto qt = [&](double t) -> RrprJoints {
    return q0 + t * v + 0.5 * t * t * w;
  };
  for (double t : {0.0, 0.5, 1.3}) {
    const RrprJoints q = qt(t), qd = v + t * w;
    const double h = 1e-4;
    const RrprTask xp = RrprForward(m, qt(t + h)),
                   xm = RrprForward(m, qt(t - h)), x0 = RrprForward(m, q);
    const RrprTask xd_fd = (xp - xm) / (2 * h);
    const RrprTask xdd_fd = (xp - 2 * x0 + xm) / (h * h);
    const RrprTask xd = RrprTaskVelocity(m, q, qd);
    const RrprTask xdd = RrprTaskAcceleration(m, q, qd, w);
    EXPECT_LT((xd - xd_fd).norm(), 1e-5);
    EXPECT_LT((xdd - xdd_fd).norm(), 1e-2);
    // Inverse (Eq. 10) recovers the joint motion, J̇·Q̇ term included.
    EXPECT_LT((RrprJointVelocity(m, q, xd, "p") - qd).norm(), 1e-9);
    EXPECT_LT((RrprJointAcceleration(m, q, qd, xdd, "p") - w).norm(), 1e-8);
    // Without the J̇·Q̇ term the answer would be wrong: the term matters here.
    const RrprJoints naive = RrprJacobian(m, q).partialPivLu().solve(xdd);
    EXPECT_GT((naive - w).norm(), 1e-3);
  }
}

TEST(RrprTest, LimitsAreChecked) {
  RrprModel m = TestModel();
  EXPECT_TRUE(RrprWithinLimits(m, RrprJoints{0.0, 0.5, 300.0, 0.1}));
  EXPECT_FALSE(RrprWithinLimits(m, RrprJoints{0.0, 0.5, -3.0, 0.1}));
  EXPECT_FALSE(RrprWithinLimits(m, RrprJoints{0.0, 0.5, 1300.0, 0.1}));
}

}  // namespace
}  // namespace utcell::kinematics
