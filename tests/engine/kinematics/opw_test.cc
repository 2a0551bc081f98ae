#include "engine/kinematics/opw.h"

#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <utility>
#include <vector>

#include "engine/core/errors.h"
#include "engine/kinematics/staubli.h"
#include "tests/engine/kinematics/opw_reference.h"

namespace utcell::kinematics {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

// --- an independent reference: the modified-DH chain of robots.md §1
// --------------- Craig's convention: ⁱ⁻¹Tᵢ =
// RotX(αᵢ₋₁)·TransX(aᵢ₋₁)·RotZ(θᵢ)·TransZ(dᵢ). robots.md lists (0, 0, q1,
// c1)·(−90°, a1, q2 − 90°, 0)·(0, c2, q3 + 90°, b)·(+90°, 0, q4, c3)· (−90°, 0,
// q5, 0)·(+90°, 0, q6, c4); a2 (0 on every Stäubli arm) enters as a₃ of the
// fourth link, which lets the same chain check a synthetic arm with a2 ≠ 0.
Eigen::Matrix4d CraigLink(double alpha, double a, double theta, double d) {
  const double ca = std::cos(alpha), sa = std::sin(alpha);
  const double ct = std::cos(theta), st = std::sin(theta);
  Eigen::Matrix4d t;
  t << ct, -st, 0, a,                  //
      st * ca, ct * ca, -sa, -sa * d,  //
      st * sa, ct * sa, ca, ca * d,    //
      0, 0, 0, 1;
  return t;
}

Eigen::Matrix4d DhForward(const OpwModel& m, const Joints& q) {
  Joints t;
  for (int i = 0; i < 6; ++i) t[i] = m.sign[i] * q[i] + m.offset_rad[i];
  return CraigLink(0, 0, t[0], m.c1_mm) *
         CraigLink(-kPi / 2, m.a1_mm, t[1] - kPi / 2, 0) *
         CraigLink(0, m.c2_mm, t[2] + kPi / 2, m.b_mm) *
         CraigLink(kPi / 2, m.a2_mm, t[3], m.c3_mm) *
         CraigLink(-kPi / 2, 0, t[4], 0) * CraigLink(kPi / 2, 0, t[5], m.c4_mm);
}

// A made-up arm exercising what the Stäubli presets leave at zero: a2 ≠ 0,
// negative b, joint signs and offsets.
OpwModel Synthetic() {
  OpwModel m;
  m.name = "synthetic";
  m.a1_mm = 25;
  m.a2_mm = -35;
  m.b_mm = -20;
  m.c1_mm = 400;
  m.c2_mm = 315;
  m.c3_mm = 365;
  m.c4_mm = 80;
  m.offset_rad << 0.1, -kPi / 2, 0.3, 0, -0.2, 0.5;
  m.sign << -1, 1, 1, -1, 1, -1;
  m.q_min_rad = Joints::Constant(-kPi);
  m.q_max_rad = Joints::Constant(kPi);
  m.q_min_rad[3] = m.q_min_rad[5] = -2 * kPi;
  m.q_max_rad[3] = m.q_max_rad[5] = 2 * kPi;
  m.max_speed_rad_per_s = Joints::Constant(3);
  return m;
}

std::vector<OpwModel> AllModels() {
  return {Rx160(), Tx90Xl(), Rx160L(), Tx90L(), Tx90(), Synthetic()};
}

Joints RandomInLimits(const OpwModel& m, std::mt19937_64& rng) {
  Joints q;
  for (int i = 0; i < 6; ++i) {
    q[i] = std::uniform_real_distribution<double>(m.q_min_rad[i],
                                                  m.q_max_rad[i])(rng);
  }
  return q;
}

double RotationErrorRad(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return Eigen::AngleAxisd(a.transpose() * b).angle();
}

double PositionErrorMm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return (a.translation() - b.translation()).norm();
}

double MaxAngleDiffMod2Pi(const Joints& a, const Joints& b) {
  double worst = 0;
  for (int i = 0; i < 6; ++i) {
    worst = std::max(worst, std::abs(std::remainder(a[i] - b[i], 2 * kPi)));
  }
  return worst;
}

bool AllFinite(const IkSolutions& s) {
  for (const IkSolution& b : s.branch) {
    if (!b.q.allFinite()) return false;
  }
  return true;
}

// Every valid branch reproduces X; returns the worst errors.
void ExpectValidBranchesReproduce(const OpwModel& m, const IkSolutions& s,
                                  const Eigen::Isometry3d& X, double tol_mm,
                                  double tol_rad) {
  for (int i = 0; i < 8; ++i) {
    const IkSolution& b = s.branch[i];
    if (!b.valid()) continue;
    const Eigen::Isometry3d Xi = ForwardKinematics(m, b.q);
    EXPECT_LE(PositionErrorMm(X, Xi), tol_mm) << m.name << " branch " << i;
    EXPECT_LE(RotationErrorRad(X.linear(), Xi.linear()), tol_rad)
        << m.name << " branch " << i;
    EXPECT_TRUE(WithinLimits(m, b.q)) << m.name << " branch " << i;
  }
}

// --- forward kinematics
// ------------------------------------------------------------

TEST(OpwForward, MatchesModifiedDhChain) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> any(-2 * kPi, 2 * kPi);
  for (const OpwModel& m : AllModels()) {
    double worst_mm = 0, worst_rot = 0;
    for (int n = 0; n < 20000; ++n) {
      Joints q;
      for (int i = 0; i < 6; ++i) q[i] = any(rng);
      const Eigen::Matrix4d T = DhForward(m, q);
      const Eigen::Isometry3d X = ForwardKinematics(m, q);
      worst_mm =
          std::max(worst_mm, (T.block<3, 1>(0, 3) - X.translation()).norm());
      worst_rot = std::max(
          worst_rot, (T.block<3, 3>(0, 0) - X.linear()).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst_mm, 1e-9) << m.name;
    EXPECT_LE(worst_rot, 1e-12) << m.name;
  }
}

TEST(OpwForward, ZeroPoseStandsStraightUp) {
  for (const OpwModel& m : AllModels()) {
    if (m.name == "synthetic") continue;  // offsets move its zero pose
    const Eigen::Isometry3d X = ForwardKinematics(m, Joints::Zero());
    EXPECT_TRUE(X.linear().isApprox(Eigen::Matrix3d::Identity(), 1e-15))
        << m.name;
    const Eigen::Vector3d expected(m.a1_mm + m.a2_mm, m.b_mm,
                                   m.c1_mm + m.c2_mm + m.c3_mm + m.c4_mm);
    EXPECT_LE((X.translation() - expected).norm(), 1e-12) << m.name;
    EXPECT_LE((WristCentre(m, Joints::Zero()) -
               Eigen::Vector3d(m.a1_mm, m.b_mm, m.c1_mm + m.c2_mm + m.c3_mm))
                  .norm(),
              1e-12)
        << m.name;
  }
}

TEST(OpwForward, FlangeIsWristCentrePlusC4AlongFlangeZ) {
  std::mt19937_64 rng(12);
  for (const OpwModel& m : AllModels()) {
    for (int n = 0; n < 1000; ++n) {
      const Joints q = RandomInLimits(m, rng);
      const Eigen::Isometry3d X = ForwardKinematics(m, q);
      EXPECT_LE(
          (X.translation() - m.c4_mm * X.linear().col(2) - WristCentre(m, q))
              .norm(),
          1e-10);
    }
  }
}

// The same bits: memcmp of the doubles (−0 and +0, NaN payloads told apart).
template <typename T>
bool SameBits(const T& a, const T& b) {
  return std::memcmp(&a, &b, sizeof(T)) == 0;
}

// ForwardKinematicsAndWrist gives ForwardKinematics's and WristCentre's
// values bit for bit, and the cosines and sines of θ1, θ2: for every arm, in
// and far out of its limits (several turns), and at the angles where sines
// and cosines are exact (0, ±π/2, ±π).
TEST(OpwForward, ForwardKinematicsAndWristIsForwardKinematicsAndWristCentre) {
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> far(-20.0, 20.0);
  const double special[] = {0.0, -0.0, kPi / 2, -kPi / 2, kPi, -kPi, 1e-300};
  for (const OpwModel& m : AllModels()) {
    for (int n = 0; n < 20000; ++n) {
      Joints q;
      if (n % 3 == 0) {
        q = RandomInLimits(m, rng);
      } else {
        for (int i = 0; i < 6; ++i) q[i] = far(rng);
      }
      if (n % 7 == 0) q[n % 6] = special[n % 7 == 0 ? (n / 7) % 7 : 0];
      const FlangeAndWrist got = ForwardKinematicsAndWrist(m, q);
      const Eigen::Isometry3d X = ForwardKinematics(m, q);
      const Eigen::Vector3d w = WristCentre(m, q);
      ASSERT_TRUE(SameBits(got.X_BF.matrix(), X.matrix()))
          << m.name << " " << n;
      ASSERT_TRUE(SameBits(got.p_BWc, w)) << m.name << " " << n;
      const double t1 = m.sign[0] * q[0] + m.offset_rad[0];
      const double t2 = m.sign[1] * q[1] + m.offset_rad[1];
      ASSERT_TRUE(
          SameBits(got.c1, std::cos(t1)) && SameBits(got.s1, std::sin(t1)) &&
          SameBits(got.c2, std::cos(t2)) && SameBits(got.s2, std::sin(t2)))
          << m.name << " " << n;
    }
  }
}

// DistanceFromMultipleOfPi is |std::remainder(a, π)| bit for bit: random
// angles within and beyond ±2π, the ties (π/2, 3π/2 and their neighbours),
// the multiples of π and their neighbours, zeros, infinities and NaN.
TEST(OpwSingularity, DistanceFromMultipleOfPiIsTheRemaindersMagnitude) {
  const auto expect_same = [](double a) {
    const double want = std::abs(std::remainder(a, kPi));
    const double got = DistanceFromMultipleOfPi(a);
    if (std::isnan(want)) {
      EXPECT_TRUE(std::isnan(got)) << a;
    } else {
      EXPECT_TRUE(SameBits(got, want))
          << std::hexfloat << a << ": " << got << " != " << want;
    }
  };
  const double inf = std::numeric_limits<double>::infinity();
  for (const double a : {0.0, -0.0, 1e-320, inf, -inf,
                         std::numeric_limits<double>::quiet_NaN()}) {
    expect_same(a);
  }
  for (const double k : {0.5, 1.0, 1.5, 2.0, 2.5, 3.0}) {
    for (const double sign : {1.0, -1.0}) {
      const double at = sign * k * kPi;
      double a = at;
      for (int step = 0; step < 8; ++step) a = std::nextafter(a, -inf);
      for (int step = 0; step < 17; ++step) {
        expect_same(a);
        a = std::nextafter(a, inf);
      }
    }
  }
  std::mt19937_64 rng(32);
  std::uniform_real_distribution<double> near(-7.0, 7.0);
  std::uniform_real_distribution<double> wide(-100.0, 100.0);
  for (int n = 0; n < 200000; ++n)
    expect_same(n % 4 == 0 ? wide(rng) : near(rng));
}

// --- inverse kinematics: round trips
// -------------------------------------------------

// Random joints within limits → FK → IK: every valid branch reproduces the pose
// and one of them is the original joint vector (mod 2π), with its configuration
// flags.
void RoundTrip(const OpwModel& m, int count, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  IkSolutions sols;
  double worst_mm = 0, worst_rad = 0, worst_joint = 0;
  int not_found = 0, nan = 0, min_valid = 8;
  for (int n = 0; n < count; ++n) {
    const Joints q = RandomInLimits(m, rng);
    const Eigen::Isometry3d X = ForwardKinematics(m, q);
    const int num = InverseKinematics(m, X, &sols, q);
    min_valid = std::min(min_valid, num);
    if (!AllFinite(sols)) ++nan;
    double best = 1e9;
    int best_i = -1;
    for (int i = 0; i < 8; ++i) {
      const IkSolution& b = sols.branch[i];
      if (!b.valid()) continue;
      const Eigen::Isometry3d Xi = ForwardKinematics(m, b.q);
      worst_mm = std::max(worst_mm, PositionErrorMm(X, Xi));
      worst_rad =
          std::max(worst_rad, RotationErrorRad(X.linear(), Xi.linear()));
      const double diff = MaxAngleDiffMod2Pi(b.q, q);
      if (diff < best) {
        best = diff;
        best_i = i;
      }
    }
    if (best_i < 0 || best > 1e-9) {
      ++not_found;
      continue;
    }
    worst_joint = std::max(worst_joint, best);
    EXPECT_EQ(sols.branch[best_i].config, ConfigurationOf(m, q))
        << m.name << " q = " << q.transpose();
  }
  EXPECT_EQ(nan, 0) << m.name;
  EXPECT_GE(min_valid, 1) << m.name;
  EXPECT_EQ(not_found, 0) << m.name;
  EXPECT_LE(worst_mm, 1e-9) << m.name;
  EXPECT_LE(worst_rad, 1e-9) << m.name;
  EXPECT_LE(worst_joint, 1e-9) << m.name;
  std::printf(
      "%-9s %d poses: worst %.2e mm, %.2e rad, original joints to %.2e rad\n",
      m.name.c_str(), count, worst_mm, worst_rad, worst_joint);
}

TEST(OpwInverse, RoundTripRx160) { RoundTrip(Rx160(), 100000, 21); }
TEST(OpwInverse, RoundTripTx90Xl) { RoundTrip(Tx90Xl(), 100000, 22); }
TEST(OpwInverse, RoundTripOtherPresets) {
  RoundTrip(Rx160L(), 10000, 23);
  RoundTrip(Tx90L(), 10000, 24);
  RoundTrip(Tx90(), 10000, 25);
}
TEST(OpwInverse, RoundTripSyntheticWithA2SignsAndOffsets) {
  RoundTrip(Synthetic(), 20000, 26);
}

TEST(OpwInverse, TypicalPoseHasEightDistinctValidBranchesWithTheirFlags) {
  // The synthetic arm's wide limits admit all eight branches of a mid-range
  // pose; each carries the flags its joints have, and no two coincide.
  const OpwModel m = Synthetic();
  Joints q;
  q << 0.3, 0.2, 0.4, 0.5, 0.6, 0.7;
  IkSolutions sols;
  EXPECT_EQ(InverseKinematics(m, ForwardKinematics(m, q), &sols), 8);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ(BranchIndex(sols.branch[i].config), i);
    EXPECT_EQ(ConfigurationOf(m, sols.branch[i].q), sols.branch[i].config) << i;
    for (int j = 0; j < i; ++j) {
      EXPECT_GT(MaxAngleDiffMod2Pi(sols.branch[i].q, sols.branch[j].q), 1e-3);
    }
  }
}

// --- singular and boundary poses
// -----------------------------------------------------

TEST(OpwInverse, WristSingularQ5ZeroUsesHintForQ4) {
  std::mt19937_64 rng(31);
  for (const OpwModel& m : {Rx160(), Tx90Xl()}) {
    IkSolutions sols;
    int hinted = 0;
    for (int n = 0; n < 2000; ++n) {
      Joints q = RandomInLimits(m, rng);
      q[4] = 0;
      const Eigen::Isometry3d X = ForwardKinematics(m, q);
      ASSERT_GE(InverseKinematics(m, X, &sols, q), 1);
      ASSERT_TRUE(AllFinite(sols));
      ExpectValidBranchesReproduce(m, sols, X, 1e-9, 1e-9);
      const IkSolution& own = sols.branch[BranchIndex(ConfigurationOf(m, q))];
      ASSERT_TRUE(own.valid());
      EXPECT_LE((own.q.head<3>() - q.head<3>()).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_LE(std::abs(own.q[4]), 1e-9);
      // Only q4 + q6 is defined by the pose; q4 is the hint's wherever |θ5|
      // came out below 1e-12 (elsewhere, e.g. next to a stretched elbow,
      // rounding of q3 tilts the wrist by ~1e-11 rad and that tilt's direction
      // fixes q4).
      EXPECT_LE(
          std::abs(std::remainder(own.q[3] + own.q[5] - q[3] - q[5], 2 * kPi)),
          1e-9);
      if (std::abs(own.q[4]) <= 1e-12) {
        ++hinted;
        EXPECT_LE(std::abs(std::remainder(own.q[3] - q[3], 2 * kPi)), 1e-12);
      }
    }
    EXPECT_GE(hinted, 1980) << m.name;
  }
}

TEST(OpwInverse, StretchedElbowQ3ZeroHasNoNanAndCoincidentElbows) {
  std::mt19937_64 rng(32);
  for (const OpwModel& m : {Rx160(), Tx90Xl()}) {
    IkSolutions sols;
    for (int n = 0; n < 2000; ++n) {
      Joints q = RandomInLimits(m, rng);
      q[2] = 0;
      const Eigen::Isometry3d X = ForwardKinematics(m, q);
      ASSERT_GE(InverseKinematics(m, X, &sols, q), 1);
      ASSERT_TRUE(AllFinite(sols));
      ExpectValidBranchesReproduce(m, sols, X, 1e-9, 1e-9);
      const Configuration c = ConfigurationOf(m, q);
      Configuration other = c;
      other.elbow = c.elbow == Elbow::kUp ? Elbow::kDown : Elbow::kUp;
      const IkSolution& a = sols.branch[BranchIndex(c)];
      const IkSolution& b = sols.branch[BranchIndex(other)];
      ASSERT_TRUE(a.reachable && b.reachable);
      // Stretched: both elbow branches are the original joints. The
      // wrist-centre position fixes q3 only to √(rounding) ≈ 5e-8 rad, and q4,
      // q6 follow that error amplified by 1/|q5| (only q4 + q6 is well defined
      // near q5 = 0).
      for (const IkSolution* s : {&a, &b}) {
        EXPECT_LE((s->q.head<3>() - q.head<3>()).cwiseAbs().maxCoeff(), 1e-7);
        EXPECT_LE(std::abs(s->q[4] - q[4]), 1e-7);
        EXPECT_LE(
            std::abs(std::remainder(s->q[3] + s->q[5] - q[3] - q[5], 2 * kPi)),
            1e-7);
      }
    }
  }
}

// q2, q3 such that the wrist centre lies in the plane x' = 0 through J1 (for
// RX160, b = 0, on the J1 axis itself).
Joints ShoulderSingular(const OpwModel& m, double q1, double q2, double q4,
                        double q5, double q6) {
  const double s23 = -(m.a1_mm + m.c2_mm * std::sin(q2)) / m.c3_mm;
  Joints q;
  q << q1, q2, std::asin(s23) - q2, q4, q5, q6;
  return q;
}

TEST(OpwInverse, WristCentreOnTheJ1AxisUsesHintForQ1) {
  const OpwModel m = Rx160();
  std::mt19937_64 rng(33);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  IkSolutions sols;
  for (int n = 0; n < 2000; ++n) {
    const Joints q = ShoulderSingular(m, 2.5 * u(rng), 0.5 * u(rng), 4 * u(rng),
                                      0.2 + 1.5 * std::abs(u(rng)), 4 * u(rng));
    ASSERT_TRUE(WithinLimits(m, q)) << q.transpose();
    const Eigen::Isometry3d X = ForwardKinematics(m, q);
    ASSERT_LE(MeasureSingularity(m, q).shoulder_radius_mm, 1e-9);
    ASSERT_GE(InverseKinematics(m, X, &sols, q), 1);
    ASSERT_TRUE(AllFinite(sols));
    ExpectValidBranchesReproduce(m, sols, X, 1e-9, 1e-9);
    // x' is ±rounding here, so the original's Front/Back flag is a coin toss;
    // the Front branch takes q1 from the hint and is the original.
    double best = 1e9;
    for (const IkSolution& b : sols.branch) {
      if (b.valid()) best = std::min(best, MaxAngleDiffMod2Pi(b.q, q));
    }
    EXPECT_LE(best, 1e-9) << q.transpose();
  }
}

TEST(OpwInverse, OffsetShoulderSingularityOfTx90XlIsReproduced) {
  // b = 50 mm keeps the wrist centre off the J1 axis; x' = 0 is its singular
  // plane.
  const OpwModel m = Tx90Xl();
  std::mt19937_64 rng(34);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  IkSolutions sols;
  for (int n = 0; n < 2000; ++n) {
    const Joints q = ShoulderSingular(m, 3 * u(rng), 0.5 * u(rng), 4 * u(rng),
                                      0.2 + 1.5 * std::abs(u(rng)), 4 * u(rng));
    const Eigen::Isometry3d X = ForwardKinematics(m, q);
    EXPECT_NEAR(MeasureSingularity(m, q).shoulder_radius_mm, 50.0, 1e-9);
    EXPECT_LE(MeasureSingularity(m, q).shoulder_plane_mm, 1e-9);
    ASSERT_GE(InverseKinematics(m, X, &sols, q), 1);
    ASSERT_TRUE(AllFinite(sols));
    ExpectValidBranchesReproduce(m, sols, X, 1e-9, 1e-9);
    double best = 1e9;
    for (const IkSolution& b : sols.branch) {
      if (b.valid()) best = std::min(best, MaxAngleDiffMod2Pi(b.q, q));
    }
    // x' = 0 makes q1 depend on √(rounding) of the position, as at the elbow.
    EXPECT_LE(best, 1e-6);
  }
}

TEST(OpwInverse, JointsAtTheirLimitsRoundTrip) {
  for (const OpwModel& m : {Rx160(), Tx90Xl()}) {
    IkSolutions sols;
    for (int corner = 0; corner < 64; ++corner) {
      Joints q;
      for (int i = 0; i < 6; ++i) {
        q[i] = (corner >> i) & 1 ? m.q_max_rad[i] : m.q_min_rad[i];
      }
      const Eigen::Isometry3d X = ForwardKinematics(m, q);
      ASSERT_GE(InverseKinematics(m, X, &sols, q), 1)
          << m.name << " " << corner;
      ASSERT_TRUE(AllFinite(sols));
      ExpectValidBranchesReproduce(m, sols, X, 1e-9, 1e-9);
      const IkSolution& own = sols.branch[BranchIndex(ConfigurationOf(m, q))];
      ASSERT_TRUE(own.valid()) << m.name << " corner " << corner;
      EXPECT_LE(MaxAngleDiffMod2Pi(own.q, q), 1e-9);
    }
  }
}

TEST(OpwInverse, UnreachablePoseHasNoValidSolutionAndNoNan) {
  for (const OpwModel& m : {Rx160(), Tx90Xl()}) {
    IkSolutions sols;
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() << 4000, 0, 500;  // beyond c2 + c3 + c4 of both
    EXPECT_EQ(InverseKinematics(m, X, &sols), 0) << m.name;
    EXPECT_TRUE(AllFinite(sols));
    for (const IkSolution& b : sols.branch) EXPECT_FALSE(b.reachable);
    Selection sel;
    EXPECT_FALSE(SelectNearest(m, sols, Joints::Zero(), SelectOptions{}, &sel));
    EXPECT_EQ(sel.branch, -1);
  }
  // Wrist centre inside the |b| = 50 mm cylinder about J1 of the TX90XL.
  const OpwModel tx = Tx90Xl();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() << 10, 20, 900 + tx.c4_mm;
  IkSolutions sols;
  EXPECT_EQ(InverseKinematics(tx, X, &sols), 0);
  EXPECT_TRUE(AllFinite(sols));
  // Just beyond the stretched reach: c2 + c3 + 1e-6 mm from J2, straight up.
  const OpwModel rx = Rx160();
  X.translation() << rx.a1_mm, 0,
      rx.c1_mm + rx.c2_mm + rx.c3_mm + 1e-6 + rx.c4_mm;
  InverseKinematics(rx, X, &sols);
  EXPECT_FALSE(sols.branch[0].reachable);
  X.translation().z() -= 2e-6;
  InverseKinematics(rx, X, &sols);
  EXPECT_TRUE(sols.branch[0].reachable);
}

TEST(OpwInverse, OutOfLimitBranchesAreFlaggedNotDropped) {
  // The RX160 J1 range ±160° cannot take q1 = 170°.
  const OpwModel m = Rx160();
  Joints q;
  q << 170 * kDeg, 0.3, 0.8, 0.1, 0.5, 0.2;
  IkSolutions sols;
  InverseKinematics(m, ForwardKinematics(m, q), &sols);
  const IkSolution& own = sols.branch[BranchIndex(ConfigurationOf(m, q))];
  EXPECT_TRUE(own.reachable);
  EXPECT_FALSE(own.in_limits);
  EXPECT_LE(MaxAngleDiffMod2Pi(own.q, q), 1e-9);
}

// The IK takes θ2 of both elbow signs from one atan2, which holds only if
// atan2(−y, x) is −atan2(y, x) to the bit in this libm.
TEST(OpwInverse, Atan2IsOddInItsFirstArgument) {
  std::mt19937_64 rng(35);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int n = 0; n < 200000; ++n) {
    const double y = std::ldexp(std::abs(u(rng)), n % 60 - 30);
    const double x = std::ldexp(u(rng), (n / 60) % 60 - 30);
    const double plus = std::atan2(y, x);
    const double minus = std::atan2(-y, x);
    ASSERT_EQ(std::signbit(minus), !std::signbit(plus)) << y << " " << x;
    ASSERT_EQ(minus, -plus) << y << " " << x;
  }
  EXPECT_EQ(std::atan2(-0.0, -1.0), -std::atan2(0.0, -1.0));
}

// A hint many turns away (the wrist centre on the J1 axis) still gives q1 in
// (−π, π]: the slow path of the angle normalisation.
TEST(OpwInverse, HintManyTurnsAwayIsNormalised) {
  const OpwModel m = Rx160();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation() << 0, 0, 900;
  Joints hint = Joints::Zero();
  hint[0] = 0.4 + 6 * kPi;
  IkSolutions sols;
  InverseKinematics(m, X, &sols, hint);
  for (const IkSolution& b : sols.branch) {
    EXPECT_GT(b.q[0], -kPi);
    EXPECT_LE(b.q[0], kPi);
    // q1 = hint (front) or its θ1 + π (back), 2π-wrapped.
    const double turns = (b.q[0] - hint[0]) / (2 * kPi);
    const double off = b.config.shoulder == Shoulder::kFront ? 0.0 : 0.5;
    EXPECT_NEAR(turns - std::round(turns - off), off, 1e-12) << b.q[0];
  }
}

// The IK keeps constants of the last arm it solved per thread: solving for
// another arm in between changes nothing.
TEST(OpwInverse, AlternatingArmsGiveTheSameSolutions) {
  const std::vector<OpwModel> models = AllModels();
  std::mt19937_64 rng(36);
  for (int n = 0; n < 200; ++n) {
    const OpwModel& a = models[n % models.size()];
    const OpwModel& other = models[(n + 1) % models.size()];
    const Eigen::Isometry3d X = ForwardKinematics(a, RandomInLimits(a, rng));
    IkSolutions first, again, between;
    InverseKinematics(a, X, &first);
    InverseKinematics(other, X, &between);
    InverseKinematics(a, X, &again);
    for (int i = 0; i < 8; ++i) {
      ASSERT_EQ(first.branch[i].q, again.branch[i].q) << a.name;
      ASSERT_EQ(first.branch[i].valid(), again.branch[i].valid()) << a.name;
    }
  }
}

// An arm whose limits do not contain (−π, π] nor lie inside it (J1 from −1 to
// 5 rad, J2 from −4 to 0.5, J5 up to 3.5): the IK's 2π wrapping into the limits
// is not moot for it.
OpwModel ShiftedLimits() {
  OpwModel m = Tx90Xl();
  m.name = "shifted";
  m.q_min_rad[0] = -1.0;
  m.q_max_rad[0] = 5.0;
  m.q_min_rad[1] = -4.0;
  m.q_max_rad[1] = 0.5;
  m.q_max_rad[4] = 3.5;
  return m;
}

// Every output of InverseKinematics is the same, to the bit, as the code it
// replaced (tests/engine/kinematics/opw_reference.h): random poses within and
// beyond the limits, the wrist-singular, stretched-elbow and on-axis cases,
// unreachable poses and hints many turns away, on every arm.
TEST(OpwInverse, BitForBitTheSameAsTheReference) {
  std::vector<OpwModel> models = AllModels();
  models.push_back(ShiftedLimits());
  OpwModel b_minus_zero = Rx160();
  b_minus_zero.name = "b=-0";
  b_minus_zero.b_mm = -0.0;
  models.push_back(b_minus_zero);
  std::mt19937_64 rng(37);
  std::uniform_real_distribution<double> turn(-2 * kPi, 2 * kPi);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  int poses = 0, valid = 0;
  for (const OpwModel& m : models) {
    for (int n = 0; n < 40000; ++n) {
      Joints q = RandomInLimits(m, rng);
      const int kind = n % 8;
      if (kind == 1) {
        for (int i = 0; i < 6; ++i) q[i] = turn(rng);
      } else if (kind == 2) {
        q[4] = (n & 8) ? 0.0 : kPi;  // wrist singular
      } else if (kind == 3) {
        q[2] = 0.0;  // stretched elbow (a2 = 0)
      }
      Eigen::Isometry3d X = ForwardKinematics(m, q);
      if (kind == 4) {
        // The wrist centre on (or next to) the J1 axis.
        const Eigen::Vector3d c = X.translation() - m.c4_mm * X.linear().col(2);
        const double eps = (n & 8) ? 0.0 : 1e-10;
        X.translation() -= Eigen::Vector3d(c.x() - eps, c.y(), 0.0);
      } else if (kind == 5) {
        X.translation() *= 1.0 + 3.0 * unit(rng);  // mostly unreachable
      }
      Joints hint = Joints::Zero();
      if (kind >= 4) {
        for (int i = 0; i < 6; ++i) hint[i] = 20.0 * turn(rng);
      }
      IkSolutions got, want;
      const int num = InverseKinematics(m, X, &got, hint);
      const int want_num = reference::InverseKinematics(m, X, &want, hint);
      ASSERT_EQ(num, want_num) << m.name << " q = " << q.transpose();
      for (int i = 0; i < 8; ++i) {
        const IkSolution& g = got.branch[i];
        const IkSolution& w = want.branch[i];
        ASSERT_EQ(std::memcmp(g.q.data(), w.q.data(), sizeof(double) * 6), 0)
            << m.name << " branch " << i << " q = " << q.transpose()
            << "\n got  " << g.q.transpose() << "\n want " << w.q.transpose();
        ASSERT_EQ(g.config, w.config) << m.name << " branch " << i;
        ASSERT_EQ(g.reachable, w.reachable) << m.name << " branch " << i;
        ASSERT_EQ(g.in_limits, w.in_limits) << m.name << " branch " << i;
      }
      ++poses;
      valid += num;
    }
  }
  std::printf("%d poses, %d valid branches, all bit for bit\n", poses, valid);
}

// The IK keeps ψ3, k and the facts of the last arm seen per thread, keyed on
// a2, c3, the offsets, the signs and the limits: alternating, call by call,
// between an arm and a copy with any one of those changed gives each arm's
// own results, bit for bit.
TEST(OpwInverse, PerThreadArmCacheFollowsEveryChangeOfTheArm) {
  const OpwModel base = Synthetic();
  std::vector<OpwModel> variants;
  const auto add = [&](const char* what, auto change) {
    OpwModel v = base;
    v.name = what;
    change(v);
    variants.push_back(v);
  };
  add("a2", [](OpwModel& v) { v.a2_mm = -30; });
  add("c3", [](OpwModel& v) { v.c3_mm = 380; });
  for (int i = 0; i < 6; ++i) {
    add("offset", [i](OpwModel& v) { v.offset_rad[i] += 0.25; });
    add("sign", [i](OpwModel& v) { v.sign[i] = -v.sign[i]; });
    add("q_min", [i](OpwModel& v) { v.q_min_rad[i] = -1.0; });
    add("q_max", [i](OpwModel& v) { v.q_max_rad[i] = 1.0; });
  }
  OpwModel identity = Rx160();  // the fast path's arm, then one that is not
  OpwModel offset = identity;
  offset.name = "offset";
  offset.offset_rad[2] = -0.5;
  std::vector<std::pair<OpwModel, OpwModel>> pairs;
  for (const OpwModel& v : variants) pairs.emplace_back(base, v);
  pairs.emplace_back(identity, offset);
  std::mt19937_64 rng(53);
  for (const auto& [a, b] : pairs) {
    for (int n = 0; n < 400; ++n) {
      const OpwModel& m = n % 2 == 0 ? a : b;
      const Eigen::Isometry3d X =
          ForwardKinematics(m, RandomInLimits(base, rng));
      IkSolutions got, want;
      ASSERT_EQ(InverseKinematics(m, X, &got),
                reference::InverseKinematics(m, X, &want, Joints::Zero()))
          << b.name;
      for (int i = 0; i < 8; ++i) {
        const IkSolution& g = got.branch[i];
        const IkSolution& w = want.branch[i];
        ASSERT_EQ(std::memcmp(g.q.data(), w.q.data(), sizeof(double) * 6), 0)
            << b.name << " branch " << i;
        ASSERT_EQ(g.config, w.config) << b.name << " branch " << i;
        ASSERT_EQ(g.reachable, w.reachable) << b.name << " branch " << i;
        ASSERT_EQ(g.in_limits, w.in_limits) << b.name << " branch " << i;
      }
    }
  }
}

TEST(OpwInverse, NonFinitePoseThrows) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.translation().x() = std::nan("");
  IkSolutions sols;
  EXPECT_THROW(InverseKinematics(Rx160(), X, &sols), InvalidArgument);
  // Any of the 16 entries, NaN or ±infinity.
  const double inf = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 16; ++k) {
    for (const double bad : {std::nan(""), inf, -inf}) {
      Eigen::Isometry3d Y = ForwardKinematics(Rx160(), Joints::Zero());
      Y.matrix().data()[k] = bad;
      EXPECT_THROW(InverseKinematics(Rx160(), Y, &sols), InvalidArgument)
          << "entry " << k << " = " << bad;
    }
  }
  EXPECT_GT(InverseKinematics(
                Rx160(), ForwardKinematics(Rx160(), Joints::Zero()), &sols),
            0);
}

// --- limits and speeds
// ---------------------------------------------------------------

TEST(OpwLimits, WrapIntoLimitsPicksTheVariantNearestTheReference) {
  const OpwModel rx = Rx160();
  Joints ref = Joints::Zero();
  ref[3] = 200 * kDeg;
  Joints q = Joints::Zero();
  q[3] = -170 * kDeg;
  ASSERT_TRUE(WrapIntoLimits(rx, ref, &q));
  EXPECT_NEAR(q[3], 190 * kDeg, 1e-12);
  ref[3] = -200 * kDeg;
  q[3] = 100 *
         kDeg;  // both 100° and −260° are within ±270°; −260° is nearer −200°
  ASSERT_TRUE(WrapIntoLimits(rx, ref, &q));
  EXPECT_NEAR(q[3], -260 * kDeg, 1e-12);
  q[3] = 0;
  q[0] = 170 * kDeg;  // J1 ±160°: no variant
  EXPECT_FALSE(WrapIntoLimits(rx, ref, &q));

  const OpwModel tx = Tx90Xl();  // J1 ±180°: ±π are both allowed
  q = Joints::Zero();
  q[0] = kPi;
  ref = Joints::Zero();
  ref[0] = -3.0;
  ASSERT_TRUE(WrapIntoLimits(tx, ref, &q));
  EXPECT_NEAR(q[0], -kPi, 1e-12);
  // Limit tolerance: a hair beyond the limit is accepted (not wrapped, not
  // clamped).
  q = Joints::Zero();
  q[1] = tx.q_max_rad[1] + 0.5 * kLimitToleranceRad;
  EXPECT_TRUE(WithinLimits(tx, q));
  q[1] = tx.q_max_rad[1] + 2 * kLimitToleranceRad;
  EXPECT_FALSE(WithinLimits(tx, q));
}

TEST(OpwLimits, MinMoveTimeIsTheSlowestJoint) {
  const OpwModel m = Rx160();
  Joints to = Joints::Zero();
  to[0] = 100 * kDeg;  // 0.5 s at 200°/s
  to[5] = 400 * kDeg;  // 0.46 s at 870°/s
  EXPECT_NEAR(MinMoveTimeS(m, Joints::Zero(), to), 0.5, 1e-12);
  EXPECT_NEAR(MinMoveTimeS(m, to, Joints::Zero()), 0.5, 1e-12);
}

TEST(OpwModelCheck, ValidateRejectsBadModels) {
  for (const OpwModel& m : AllModels()) EXPECT_NO_THROW(ValidateModel(m));
  OpwModel m = Rx160();
  m.c2_mm = 0;
  EXPECT_THROW(ValidateModel(m), InvalidArgument);
  m = Rx160();
  m.sign[2] = 2;
  EXPECT_THROW(ValidateModel(m), InvalidArgument);
  m = Rx160();
  m.q_min_rad[4] = m.q_max_rad[4];
  try {
    ValidateModel(m);
    ADD_FAILURE() << "no throw";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "q_min_rad[4]");
  }
  m = Rx160();
  m.max_speed_rad_per_s[0] = 0;
  EXPECT_THROW(ValidateModel(m), InvalidArgument);
  m = Rx160();
  m.name.clear();
  EXPECT_THROW(ValidateModel(m), InvalidArgument);
}

// --- branch selection along paths
// -----------------------------------------------------

// A smooth random joint path: q(t) = centre + Σ amplitude·sin(ω·t + φ), t ∈ [0,
// 1].
struct SmoothPath {
  Joints centre, amp1, amp2, w1, w2, ph1, ph2;
  Joints At(double t) const {
    Joints q;
    for (int i = 0; i < 6; ++i) {
      q[i] = centre[i] + amp1[i] * std::sin(w1[i] * t + ph1[i]) +
             amp2[i] * std::sin(w2[i] * t + ph2[i]);
    }
    return q;
  }
};

SmoothPath RandomPath(const OpwModel& m, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  SmoothPath p;
  for (int i = 0; i < 6; ++i) {
    const double span = m.q_max_rad[i] - m.q_min_rad[i];
    p.amp1[i] = 0.15 * span * u(rng);
    p.amp2[i] = 0.05 * span * u(rng);
    const double room = 0.5 * span - p.amp1[i] - p.amp2[i];
    p.centre[i] =
        0.5 * (m.q_min_rad[i] + m.q_max_rad[i]) + room * (2 * u(rng) - 1);
    p.w1[i] = 2 + 4 * u(rng);
    p.w2[i] = 8 + 8 * u(rng);
    p.ph1[i] = 2 * kPi * u(rng);
    p.ph2[i] = 2 * kPi * u(rng);
  }
  return p;
}

bool FarFromSingularities(const OpwModel& m, const Joints& q) {
  const SingularityMeasures s = MeasureSingularity(m, q);
  return s.wrist_rad > 0.05 && s.elbow_rad > 0.05 && s.shoulder_plane_mm > 50;
}

TEST(OpwSelect, NearestHoldsConfigurationAndFollowsSmoothPaths) {
  std::mt19937_64 rng(41);
  for (const OpwModel& m : {Rx160(), Tx90Xl()}) {
    int paths = 0, beyond_pi = 0;
    IkSolutions sols;
    Selection sel;
    while (paths < 50) {
      const SmoothPath path = RandomPath(m, rng);
      constexpr int kSteps = 2000;
      bool usable = true;
      for (int n = 0; n <= kSteps && usable; ++n) {
        usable = WithinLimits(m, path.At(n / double(kSteps))) &&
                 FarFromSingularities(m, path.At(n / double(kSteps)));
      }
      if (!usable) continue;
      ++paths;
      Joints prev = path.At(0);
      SelectOptions opt;
      opt.config = ConfigurationOf(m, prev);
      double worst = 0, max_step = 0, max_path_step = 0;
      for (int n = 1; n <= kSteps; ++n) {
        const Joints q = path.At(n / double(kSteps));
        ASSERT_TRUE(InverseKinematicsNearest(m, ForwardKinematics(m, q), prev,
                                             opt, &sols, &sel))
            << m.name << " step " << n;
        EXPECT_EQ(sel.config, *opt.config);
        EXPECT_FALSE(sel.wrist_held);
        worst = std::max(worst, (sel.q - q).cwiseAbs().maxCoeff());
        max_step = std::max(max_step, (sel.q - prev).cwiseAbs().maxCoeff());
        max_path_step = std::max(
            max_path_step,
            (q - path.At((n - 1) / double(kSteps))).cwiseAbs().maxCoeff());
        if (std::abs(q[3]) > kPi || std::abs(q[5]) > kPi) ++beyond_pi;
        prev = sel.q;
      }
      // The selection is the path itself (J4/J6 beyond ±180° included), so it
      // is as continuous as the path.
      EXPECT_LE(worst, 1e-9) << m.name;
      EXPECT_LE(max_step, max_path_step + 1e-8) << m.name;
    }
    EXPECT_GT(beyond_pi, 0)
        << m.name << ": the paths never exercised the J4/J6 wrap";
  }
}

TEST(OpwSelect, NearestIsTheOriginalAndAHeldConfigurationIsHonoured) {
  const OpwModel m = Synthetic();
  Joints q;
  q << 0.3, 0.2, 0.4, 0.5, 0.6, 0.7;
  IkSolutions sols;
  InverseKinematics(m, ForwardKinematics(m, q), &sols);
  Selection sel;
  ASSERT_TRUE(SelectNearest(m, sols, q, SelectOptions{}, &sel));
  EXPECT_LE(MaxAngleDiffMod2Pi(sel.q, q), 1e-9);
  EXPECT_LE(sel.distance, 1e-18);
  // Holding a configuration that q does not have picks another branch.
  SelectOptions other;
  Configuration c = ConfigurationOf(m, q);
  c.elbow = c.elbow == Elbow::kUp ? Elbow::kDown : Elbow::kUp;
  other.config = c;
  ASSERT_TRUE(SelectNearest(m, sols, q, other, &sel));
  EXPECT_EQ(sel.config, c);
  EXPECT_EQ(sel.branch, BranchIndex(c));
  SelectOptions bad;
  bad.weight[2] = -1;
  EXPECT_THROW(SelectNearest(m, sols, q, bad, &sel), InvalidArgument);
  bad = SelectOptions{};
  bad.wrist_hold_rad = -1;
  EXPECT_THROW(SelectNearest(m, sols, q, bad, &sel), InvalidArgument);
}

TEST(OpwSelect, WristHoldBandKeepsQ4AndBoundsThePoseError) {
  // A Cartesian orientation path that passes 2e-5 rad from the wrist
  // singularity: the exact q4 swings through ~180° within a few steps; the band
  // holds it.
  const OpwModel m = Rx160();
  Joints q0;
  q0 << 0.2, 0.4, 1.0, 0.3, 0.0, 0.5;
  const Eigen::Isometry3d X0 = ForwardKinematics(m, q0);
  SelectOptions opt;
  opt.wrist_hold_rad = 1e-4;
  opt.config = Configuration{Shoulder::kFront, Elbow::kUp, Wrist::kNoFlip};
  IkSolutions sols;
  Selection sel;
  Joints prev = q0;
  prev[4] = 0.01;
  double worst_rad = 0, worst_mm = 0, max_q4_step = 0;
  int held = 0;
  for (int n = -200; n <= 200; ++n) {
    // Tilt the flange about an axis that passes 2e-5 rad beside the forearm
    // axis.
    const double t = n * 4e-7;
    const Eigen::Matrix3d tilt =
        (Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(2e-5, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
    Eigen::Isometry3d X = X0;
    X.linear() = X0.linear() * tilt;
    ASSERT_TRUE(InverseKinematicsNearest(m, X, prev, opt, &sols, &sel)) << n;
    ASSERT_TRUE(sel.q.allFinite());
    const Eigen::Isometry3d Xs = ForwardKinematics(m, sel.q);
    const double err_rad = RotationErrorRad(X.linear(), Xs.linear());
    const double err_mm = PositionErrorMm(X, Xs);
    if (sel.wrist_held) {
      ++held;
      EXPECT_EQ(sel.q[3], prev[3]);
      EXPECT_LE(err_rad, opt.wrist_hold_rad);
      EXPECT_LE(err_mm, opt.wrist_hold_rad * m.c4_mm);
    } else {
      EXPECT_LE(err_rad, 1e-9);
      EXPECT_LE(err_mm, 1e-9);
    }
    worst_rad = std::max(worst_rad, err_rad);
    worst_mm = std::max(worst_mm, err_mm);
    max_q4_step = std::max(max_q4_step, std::abs(sel.q[3] - prev[3]));
    prev = sel.q;
  }
  EXPECT_EQ(held, 401);  // |q5| ≤ √(8e-5² + 2e-5²) < 1e-4 rad throughout
  EXPECT_EQ(max_q4_step, 0.0);
  EXPECT_GT(worst_rad, 0.0);
  std::printf("wrist hold: worst deviation %.2e rad, %.2e mm\n", worst_rad,
              worst_mm);

  // The same path without the band: exact poses, but q4 swings.
  opt.wrist_hold_rad = 0;
  prev = q0;
  prev[4] = 0.01;
  double q4_min = 1e9, q4_max = -1e9;
  for (int n = -200; n <= 200; ++n) {
    const double t = n * 4e-7;
    Eigen::Isometry3d X = X0;
    X.linear() =
        X0.linear() * (Eigen::AngleAxisd(t, Eigen::Vector3d::UnitX()) *
                       Eigen::AngleAxisd(2e-5, Eigen::Vector3d::UnitY()))
                          .toRotationMatrix();
    ASSERT_TRUE(InverseKinematicsNearest(m, X, prev, opt, &sols, &sel));
    EXPECT_LE(
        RotationErrorRad(X.linear(), ForwardKinematics(m, sel.q).linear()),
        1e-9);
    q4_min = std::min(q4_min, sel.q[3]);
    q4_max = std::max(q4_max, sel.q[3]);
    prev = sel.q;
  }
  EXPECT_GT(q4_max - q4_min, 2.0);  // atan2(±8e-5, 2e-5): a swing of ~150°
}

TEST(OpwSelect, CrossingTheWristSingularityStaysContinuousWhenTheFlagIsFree) {
  // q5 goes from +0.2 to −0.2 through 0 with the other joints smooth: with the
  // wrist flag left free the nearest branch follows through, the flag changes
  // once.
  for (const OpwModel& m : {Rx160(), Tx90Xl()}) {
    auto at = [](double t) {
      Joints q;
      q << 0.3 + 0.2 * t, 0.3, 0.9 - 0.3 * t, 1.0 + 0.5 * t, 0.2 - 0.4 * t,
          -0.5 + t;
      return q;
    };
    SelectOptions opt;  // config free
    IkSolutions sols;
    Selection sel;
    Joints prev = at(0);
    double worst = 0;
    int flips = 0;
    Wrist last = Wrist::kNoFlip;
    for (int n = 1; n <= 1000; ++n) {
      const Joints q = at(n / 1000.0);
      ASSERT_TRUE(InverseKinematicsNearest(m, ForwardKinematics(m, q), prev,
                                           opt, &sols, &sel));
      if (!sel.wrist_held)
        worst = std::max(worst, (sel.q - q).cwiseAbs().maxCoeff());
      EXPECT_LE((sel.q - prev).cwiseAbs().maxCoeff(), 2e-3)
          << m.name << " " << n;
      if (sel.config.wrist != last) ++flips;
      last = sel.config.wrist;
      prev = sel.q;
    }
    EXPECT_LE(worst, 1e-9) << m.name;
    EXPECT_EQ(flips, 1) << m.name;
  }
}

// --- Jacobian and singularity measures
// --------------------------------------------------

TEST(OpwJacobian, MatchesFiniteDifferencesOfForwardKinematics) {
  std::mt19937_64 rng(51);
  for (const OpwModel& m : AllModels()) {
    double worst_lin = 0, worst_ang = 0;
    for (int n = 0; n < 500; ++n) {
      const Joints q = RandomInLimits(m, rng);
      Jacobian J;
      GeometricJacobian(m, q, &J);
      constexpr double h = 1e-6;
      for (int i = 0; i < 6; ++i) {
        Joints qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Eigen::Isometry3d Xp = ForwardKinematics(m, qp);
        const Eigen::Isometry3d Xm = ForwardKinematics(m, qm);
        const Eigen::Vector3d v =
            (Xp.translation() - Xm.translation()) / (2 * h);
        const Eigen::AngleAxisd d(Xp.linear() * Xm.linear().transpose());
        const Eigen::Vector3d w = d.axis() * d.angle() / (2 * h);
        worst_lin = std::max(worst_lin, (v - J.block<3, 1>(0, i)).norm());
        worst_ang = std::max(worst_ang, (w - J.block<3, 1>(3, i)).norm());
      }
    }
    EXPECT_LE(worst_lin, 1e-5)
        << m.name;  // mm/rad, for columns of ~2000 mm/rad
    EXPECT_LE(worst_ang, 1e-8) << m.name;
  }
}

TEST(OpwJacobian, ClosedFormManipulabilityEqualsSqrtDetJJt) {
  std::mt19937_64 rng(52);
  for (const OpwModel& m : AllModels()) {
    for (int n = 0; n < 1000; ++n) {
      const Joints q = RandomInLimits(m, rng);
      Jacobian J;
      GeometricJacobian(m, q, &J);
      const double yoshikawa =
          std::sqrt(std::max(0.0, (J * J.transpose()).determinant()));
      const double closed = MeasureSingularity(m, q).manipulability;
      EXPECT_NEAR(closed, std::abs(J.determinant()), 1e-6 + 1e-10 * closed)
          << m.name;
      EXPECT_NEAR(closed, yoshikawa, 1e-2 + 1e-8 * closed) << m.name;
    }
  }
}

TEST(OpwJacobian, MeasuresVanishAtTheirSingularities) {
  const OpwModel m = Rx160();
  Joints q;
  q << 0.3, 0.5, 0.7, 0.2, 0.0, 0.4;
  SingularityMeasures s = MeasureSingularity(m, q);
  EXPECT_EQ(s.wrist_rad, 0.0);
  EXPECT_EQ(s.manipulability, 0.0);
  EXPECT_NEAR(s.elbow_rad, 0.7, 1e-15);
  Jacobian J;
  GeometricJacobian(m, q, &J);
  EXPECT_LE(InverseConditionNumber(J, m.c2_mm + m.c3_mm), 1e-12);

  q[4] = 0.6;
  q[2] = 0.0;
  s = MeasureSingularity(m, q);
  EXPECT_EQ(s.elbow_rad, 0.0);
  EXPECT_EQ(s.manipulability, 0.0);
  EXPECT_NEAR(s.wrist_rad, 0.6, 1e-15);

  q = ShoulderSingular(m, 0.3, 0.2, 0.2, 0.6, 0.4);
  s = MeasureSingularity(m, q);
  EXPECT_LE(s.shoulder_radius_mm, 1e-9);
  EXPECT_LE(s.manipulability, 1e-3);  // vs ~1e8 mm³ away from singularities
  GeometricJacobian(m, q, &J);
  EXPECT_LE(InverseConditionNumber(J, m.c2_mm + m.c3_mm), 1e-9);

  // q3 = −ψ3 − π… and the wrist at 90°: well away from everything.
  q << 0.3, 0.2, 1.2, 0.2, 1.5, 0.4;
  s = MeasureSingularity(m, q);
  EXPECT_GT(s.manipulability, 1e7);
  GeometricJacobian(m, q, &J);
  const double inv_cond = InverseConditionNumber(J, m.c2_mm + m.c3_mm);
  EXPECT_GT(inv_cond, 0.01);
  EXPECT_LE(inv_cond, 1.0);
  EXPECT_THROW(InverseConditionNumber(J, 0.0), InvalidArgument);
}

}  // namespace
}  // namespace utcell::kinematics
