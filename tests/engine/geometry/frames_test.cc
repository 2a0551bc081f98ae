#include "engine/geometry/frames.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "engine/core/errors.h"

namespace utcell::geometry {
namespace {

Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

TEST(FramesTest, LettersAndDescriptions) {
  EXPECT_EQ(FrameLetter(Frame::kW), "W");
  EXPECT_EQ(FrameLetter(Frame::kM), "M");
  EXPECT_EQ(FrameLetter(Frame::kS), "S");
  EXPECT_EQ(FrameLetter(Frame::kFM), "FM");
  EXPECT_EQ(FrameLetter(Frame::kFS), "FS");
  EXPECT_EQ(FrameLetter(Frame::kTM), "TM");
  EXPECT_EQ(FrameLetter(Frame::kTS), "TS");
  EXPECT_EQ(FrameLetter(Frame::kP), "P");
  EXPECT_EQ(FrameLetter(Frame::kA), "A");
  EXPECT_EQ(FrameLetter(Frame::kTx), "Tx");
  EXPECT_EQ(FrameLetter(Frame::kRx), "Rx");
  EXPECT_EQ(FrameDescription(Frame::kA), "positioner axis");
  EXPECT_EQ(FrameDescription(Frame::kS), "slave base");
  static_assert(FrameLetter(Frame::kTM) == "TM");
}

TEST(FramesTest, MakeIsometryAndMonogramComposition) {
  std::mt19937_64 rng(1);
  const Eigen::Isometry3d X_AB =
      MakeIsometry(RandomRotation(rng), Eigen::Vector3d(1, -2, 3));
  const Eigen::Isometry3d X_BC =
      MakeIsometry(RandomRotation(rng), Eigen::Vector3d(-40, 5, 60));
  const Eigen::Vector3d p_C(7, 8, 9);
  // p_A = X_AB·(X_BC·p_C) = X_AC·p_C.
  const Eigen::Isometry3d X_AC = X_AB * X_BC;
  EXPECT_LT((X_AC * p_C - X_AB * (X_BC * p_C)).norm(), 1e-12);
  EXPECT_EQ(X_AB.translation(), Eigen::Vector3d(1, -2, 3));
  EXPECT_TRUE((X_AB.inverse() * X_AB).matrix().isIdentity(1e-12));
}

TEST(FramesTest, IsRotation) {
  std::mt19937_64 rng(2);
  for (int i = 0; i < 100; ++i) EXPECT_TRUE(IsRotation(RandomRotation(rng)));
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  EXPECT_FALSE(IsRotation(reflection));
  EXPECT_FALSE(IsRotation(2.0 * Eigen::Matrix3d::Identity()));
  Eigen::Matrix3d nan = Eigen::Matrix3d::Identity();
  nan(0, 1) = std::nan("");
  EXPECT_FALSE(IsRotation(nan));
}

TEST(FramesTest, NearestRotationOfPerturbedRotationIsCloseAndProper) {
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, 1e-3);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R = RandomRotation(rng);
    Eigen::Matrix3d A = R;
    for (int k = 0; k < 9; ++k) A(k) += noise(rng);
    const Eigen::Matrix3d Q = NearestRotation(A);
    EXPECT_TRUE(IsRotation(Q, 1e-12));
    EXPECT_LT(AngleBetween(Q, R), 1e-2);
    // Nearest: no closer than R itself would be the wrong answer.
    EXPECT_LE((Q - A).norm(), (R - A).norm() + 1e-15);
  }
  // An exact rotation is its own nearest rotation.
  const Eigen::Matrix3d R = RandomRotation(rng);
  EXPECT_LT((NearestRotation(R) - R).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(FramesTest, NearestRotationTurnsReflectionIntoProperRotation) {
  Eigen::Matrix3d reflection = Eigen::Matrix3d::Identity();
  reflection(2, 2) = -1.0;
  const Eigen::Matrix3d Q = NearestRotation(reflection);
  EXPECT_NEAR(Q.determinant(), 1.0, 1e-12);
  EXPECT_TRUE(IsRotation(Q, 1e-12));
}

TEST(FramesTest, NearestRotationRefusesRankDeficientAndNonFinite) {
  Eigen::Matrix3d rank1 = Eigen::Matrix3d::Zero();
  rank1(0, 0) = 1.0;
  try {
    NearestRotation(rank1, "R_SM");
    FAIL() << "rank-1 matrix accepted";
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "R_SM");
    EXPECT_NE(std::string(e.what()).find("rank < 2"), std::string::npos);
  }
  Eigen::Matrix3d inf = Eigen::Matrix3d::Identity();
  inf(1, 1) = INFINITY;
  EXPECT_THROW(NearestRotation(inf), InvalidArgument);
}

TEST(FramesTest, IsometryFromMatrixAcceptsValidTransform) {
  std::mt19937_64 rng(4);
  const Eigen::Matrix3d R = RandomRotation(rng);
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = R;
  T.topRightCorner<3, 1>() = Eigen::Vector3d(2400, -10, 35);
  // Rounded to 8 decimals, as a client would print it.
  for (int k = 0; k < 12; ++k) {
    const int r = k % 3, c = k / 3;
    T(r, c) = std::round(T(r, c) * 1e8) / 1e8;
  }
  const Eigen::Isometry3d X = IsometryFromMatrix(T, "X_SM");
  EXPECT_TRUE(IsRotation(X.linear(), 1e-14));
  EXPECT_LT((X.linear() - R).cwiseAbs().maxCoeff(), 1e-7);
  EXPECT_EQ(X.translation(), Eigen::Vector3d(2400, -10, 35));
}

TEST(FramesTest, IsometryFromMatrixRefusesBadMatrices) {
  const auto message_of = [](const Eigen::Matrix4d& T) {
    try {
      IsometryFromMatrix(T, "X_SM");
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.field(), "X_SM");
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  Eigen::Matrix4d bad_row = Eigen::Matrix4d::Identity();
  bad_row(3, 0) = 0.5;
  EXPECT_NE(message_of(bad_row).find("last row"), std::string::npos);

  Eigen::Matrix4d scaled = Eigen::Matrix4d::Identity();
  scaled(0, 0) = 1.01;
  EXPECT_NE(message_of(scaled).find("not orthonormal"), std::string::npos);

  Eigen::Matrix4d reflection = Eigen::Matrix4d::Identity();
  reflection(1, 1) = -1.0;
  EXPECT_NE(message_of(reflection).find("determinant"), std::string::npos);

  Eigen::Matrix4d nan = Eigen::Matrix4d::Identity();
  nan(0, 3) = std::nan("");
  EXPECT_NE(message_of(nan).find("non-finite"), std::string::npos);
}

TEST(FramesTest, AngleBetweenMatchesAxisAngle) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> angle(0.0, kPi);
  std::normal_distribution<double> normal;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Matrix3d R_a = RandomRotation(rng);
    const Eigen::Vector3d axis =
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
    const double theta = angle(rng);
    const Eigen::Matrix3d R_b = R_a * Eigen::AngleAxisd(theta, axis).matrix();
    EXPECT_NEAR(AngleBetween(R_a, R_b), theta, 1e-12);
  }
  // Tiny and near-π angles, where acos((tr − 1)/2) loses precision.
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_NEAR(
      AngleBetween(I,
                   Eigen::AngleAxisd(1e-9, Eigen::Vector3d::UnitX()).matrix()),
      1e-9, 1e-20);
  EXPECT_NEAR(
      AngleBetween(
          I, Eigen::AngleAxisd(kPi - 1e-9, Eigen::Vector3d::UnitY()).matrix()),
      kPi - 1e-9, 1e-12);
  EXPECT_DOUBLE_EQ(kDegPerRad * kRadPerDeg, 1.0);
}

}  // namespace
}  // namespace utcell::geometry
