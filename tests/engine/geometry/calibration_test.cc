#include "engine/geometry/calibration.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "engine/core/errors.h"
#include "engine/geometry/frames.h"

namespace utcell::geometry {
namespace {

using Points = std::vector<Eigen::Vector3d>;

Eigen::Matrix3d RandomRotation(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return q.normalized().toRotationMatrix();
}

Eigen::Vector3d RandomUnit(std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  return Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
}

// A cell like seed 000's: the slave base 2.4 m from the master base in a random
// direction and attitude.
Eigen::Isometry3d RandomCell(std::mt19937_64& rng) {
  return MakeIsometry(RandomRotation(rng), 2400.0 * RandomUnit(rng));
}

// n points spread ±400 mm per axis around `centre_M`, seen by both robots.
void MakePairs(std::mt19937_64& rng, const Eigen::Isometry3d& X_SM,
               const Eigen::Vector3d& centre_M, int n, double noise_mm,
               Points& points_M, Points& points_S) {
  std::uniform_real_distribution<double> spread(-400.0, 400.0);
  std::normal_distribution<double> noise(0.0, noise_mm);
  points_M.resize(static_cast<std::size_t>(n));
  points_S.resize(static_cast<std::size_t>(n));
  for (std::size_t i = 0; i < points_M.size(); ++i) {
    const Eigen::Vector3d p_M =
        centre_M + Eigen::Vector3d(spread(rng), spread(rng), spread(rng));
    const auto jitter = [&] {
      return Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    };
    points_S[i] = X_SM * p_M + jitter();
    points_M[i] = p_M + jitter();
  }
}

// 4 points forming a regular tetrahedron (edge ≈ 650 mm) around `centre_M`, in
// a random attitude: always well conditioned for the exact 4-point solution.
void MakeTetrahedronPairs(std::mt19937_64& rng, const Eigen::Isometry3d& X_SM,
                          const Eigen::Vector3d& centre_M, double noise_mm,
                          Points& points_M, Points& points_S) {
  const Eigen::Matrix3d R = RandomRotation(rng);
  std::normal_distribution<double> noise(0.0, noise_mm);
  const Eigen::Vector3d corners[4] = {
      {1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  points_M.clear();
  points_S.clear();
  for (const Eigen::Vector3d& corner : corners) {
    const Eigen::Vector3d p_M = centre_M + 230.0 * (R * corner);
    const auto jitter = [&] {
      return Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    };
    points_S.push_back(X_SM * p_M + jitter());
    points_M.push_back(p_M + jitter());
  }
}

void ExpectPoseNear(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                    double position_mm, double angle_rad) {
  EXPECT_LT((a.translation() - b.translation()).norm(), position_mm);
  EXPECT_LT(AngleBetween(a.linear(), b.linear()), angle_rad);
}

template <class F>
InvalidArgument CatchInvalid(F&& f) {
  try {
    f();
  } catch (const InvalidArgument& e) {
    return e;
  }
  ADD_FAILURE() << "no InvalidArgument thrown";
  return InvalidArgument("", "");
}

bool Contains(const InvalidArgument& e, const std::string& text) {
  return std::string(e.what()).find(text) != std::string::npos;
}

TEST(CalibrationTest, LeastSquaresRecoversExactTransform) {
  std::mt19937_64 rng(20);
  for (const int n : {3, 4, 8, 50}) {
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::Isometry3d X_SM = RandomCell(rng);
      Points pm, ps;
      MakePairs(rng, X_SM, Eigen::Vector3d(800, 0, 300), n, 0.0, pm, ps);
      const RobotCalibration c = CalibrateRobotsLeastSquares(pm, ps);
      EXPECT_EQ(c.method, "least_squares");
      ExpectPoseNear(c.X_SM, X_SM, 1e-9, 1e-12);
      EXPECT_TRUE(IsRotation(c.X_SM.linear(), 1e-12));
      ASSERT_EQ(c.residuals_mm.size(), static_cast<std::size_t>(n));
      EXPECT_LT(c.rms_mm, 1e-9);
      EXPECT_LT(c.max_residual_mm, 1e-9);
    }
  }
}

// Eq. 1–3: the 4×4 solved from four homogeneous point pairs.
TEST(CalibrationTest, Exact4PointSolvesEq1To3) {
  std::mt19937_64 rng(21);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Isometry3d X_SM = RandomCell(rng);
    Points pm, ps;
    MakeTetrahedronPairs(rng, X_SM, Eigen::Vector3d(800, 0, 300), 0.0, pm, ps);
    const RobotCalibration c = CalibrateRobotsExact4Point(pm, ps);
    EXPECT_EQ(c.method, "exact_4_point");
    ExpectPoseNear(c.X_SM, X_SM, 1e-8, 1e-11);
    EXPECT_LT(c.orthonormality_error, 1e-10);
    // Eq. 1 holds for each point; Eq. 4: the translation is M's origin in S.
    for (std::size_t i = 0; i < 4; ++i) {
      EXPECT_LT((c.X_SM * pm[i] - ps[i]).norm(), 1e-8);
    }
    EXPECT_LT((c.X_SM * Eigen::Vector3d::Zero() - X_SM.translation()).norm(),
              1e-8);
  }
}

// With noise the raw 3×3 of Eq. 3 is not a rotation; the result is.
TEST(CalibrationTest, Exact4PointReorthonormalisesNoisySolution) {
  std::mt19937_64 rng(22);
  const Eigen::Isometry3d X_SM = RandomCell(rng);
  Points pm, ps;
  MakeTetrahedronPairs(rng, X_SM, Eigen::Vector3d(800, 0, 300), 0.1, pm, ps);
  const RobotCalibration c = CalibrateRobotsExact4Point(pm, ps);
  EXPECT_GT(c.orthonormality_error, 1e-6);
  EXPECT_TRUE(IsRotation(c.X_SM.linear(), 1e-12));
  ExpectPoseNear(c.X_SM, X_SM, 5.0, 2e-3);
  EXPECT_GT(c.rms_mm, 0.0);
}

TEST(CalibrationTest, ReflectedDataStillGivesProperRotation) {
  std::mt19937_64 rng(23);
  Points pm, ps;
  MakePairs(rng, Eigen::Isometry3d::Identity(), Eigen::Vector3d::Zero(), 6, 0.0,
            pm, ps);
  for (Eigen::Vector3d& p : ps) p.z() = -p.z();  // a mirror, not a motion
  const RobotCalibration c = CalibrateRobotsLeastSquares(pm, ps);
  EXPECT_NEAR(c.X_SM.linear().determinant(), 1.0, 1e-12);
  EXPECT_TRUE(IsRotation(c.X_SM.linear(), 1e-12));
  EXPECT_GT(c.rms_mm, 10.0);  // the residuals expose the inconsistent data
}

TEST(CalibrationTest, ResidualsPointAtTheBadPair) {
  std::mt19937_64 rng(24);
  const Eigen::Isometry3d X_SM = RandomCell(rng);
  Points pm, ps;
  MakePairs(rng, X_SM, Eigen::Vector3d(800, 0, 300), 8, 0.0, pm, ps);
  ps[5].x() += 5.0;
  const RobotCalibration c = CalibrateRobotsLeastSquares(pm, ps);
  const auto worst =
      std::max_element(c.residuals_mm.begin(), c.residuals_mm.end());
  EXPECT_EQ(worst - c.residuals_mm.begin(), 5);
  EXPECT_DOUBLE_EQ(*worst, c.max_residual_mm);
  double sum = 0.0;
  for (const double r : c.residuals_mm) sum += r * r;
  EXPECT_NEAR(c.rms_mm, std::sqrt(sum / 8.0), 1e-12);
}

TEST(CalibrationTest, DispatchByMethod) {
  std::mt19937_64 rng(25);
  Points pm, ps;
  MakeTetrahedronPairs(rng, RandomCell(rng), Eigen::Vector3d(800, 0, 0), 0.1,
                       pm, ps);
  EXPECT_EQ(CalibrateRobots(pm, ps, CalibrationMethod::kLeastSquares).method,
            "least_squares");
  EXPECT_EQ(CalibrateRobots(pm, ps, CalibrationMethod::kExact4Point).method,
            "exact_4_point");
}

struct AccuracyFigures {
  double median_origin_mm;
  double median_rotation_deg;
  int refused;
};

AccuracyFigures MeasureAccuracy(int n, CalibrationMethod method,
                                double centre_distance_mm, int trials,
                                std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::vector<double> origin_mm, rotation_deg;
  int refused = 0;
  for (int t = 0; t < trials; ++t) {
    const Eigen::Isometry3d X_SM = RandomCell(rng);
    // The points lie between the robots, centre_distance_mm from the master
    // base on the line to the slave base.
    const Eigen::Vector3d towards_S_M =
        (X_SM.inverse() * Eigen::Vector3d::Zero()).normalized();
    Points pm, ps;
    MakePairs(rng, X_SM, centre_distance_mm * towards_S_M, n, 0.1, pm, ps);
    try {
      const RobotCalibration c = CalibrateRobots(pm, ps, method);
      origin_mm.push_back((c.X_SM.translation() - X_SM.translation()).norm());
      rotation_deg.push_back(kDegPerRad *
                             AngleBetween(c.X_SM.linear(), X_SM.linear()));
    } catch (const InvalidArgument&) {
      ++refused;  // a random triple that happens to be nearly collinear
    }
  }
  const auto median = [](std::vector<double>& v) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  return {median(origin_mm), median(rotation_deg), refused};
}

// robots.md §2: 0.1 mm noise per axis (on both robots' measurements), points
// spread ±400 mm, slave 2.4 m away: median origin error 0.32 / 0.24 / 0.17 mm
// with 3 / 4 / 8 points. The points sit 600 mm from the master base (1.8 m from
// the slave).
TEST(CalibrationTest, LeastSquaresAccuracyWithNoiseMatchesReference) {
  constexpr int kTrials = 4000;
  const struct {
    int n;
    double reference_mm;
  } cases[] = {{3, 0.32}, {4, 0.24}, {8, 0.17}};
  double previous_mm = INFINITY;
  for (const auto& c : cases) {
    const AccuracyFigures f =
        MeasureAccuracy(c.n, CalibrationMethod::kLeastSquares, 600.0, kTrials,
                        100 + static_cast<std::uint64_t>(c.n));
    std::printf(
        "least squares, %d points: median origin error %.3f mm (reference "
        "%.2f), median rotation error %.4f deg, %d of %d sets refused\n",
        c.n, f.median_origin_mm, c.reference_mm, f.median_rotation_deg,
        f.refused, kTrials);
    EXPECT_GT(f.median_origin_mm, 0.7 * c.reference_mm) << c.n << " points";
    EXPECT_LT(f.median_origin_mm, 1.3 * c.reference_mm) << c.n << " points";
    EXPECT_LT(f.median_origin_mm, previous_mm);
    EXPECT_LT(f.median_rotation_deg, 0.05);
    EXPECT_LT(f.refused, kTrials / 50);
    previous_mm = f.median_origin_mm;
  }
  // The same 3/4/8 comparison with the points midway between the robots.
  for (const int n : {3, 4, 8}) {
    const AccuracyFigures f = MeasureAccuracy(
        n, CalibrationMethod::kLeastSquares, 1200.0, kTrials, 200 + n);
    std::printf(
        "least squares, %d points, points midway (1.2 m): median origin error "
        "%.3f mm, median rotation error %.4f deg\n",
        n, f.median_origin_mm, f.median_rotation_deg);
    EXPECT_LT(f.median_origin_mm, 1.0);
  }
}

// The paper's exact solution uses the same 4 points but no redundancy in the
// rotation: it is no better than least squares with 4 points.
TEST(CalibrationTest, Exact4PointAccuracyWithNoise) {
  constexpr int kTrials = 4000;
  const AccuracyFigures exact =
      MeasureAccuracy(4, CalibrationMethod::kExact4Point, 600.0, kTrials, 300);
  const AccuracyFigures ls =
      MeasureAccuracy(4, CalibrationMethod::kLeastSquares, 600.0, kTrials, 300);
  std::printf(
      "exact 4-point: median origin error %.3f mm, median rotation error %.4f "
      "deg, %d of %d sets refused (least squares on the same sets: %.3f mm)\n",
      exact.median_origin_mm, exact.median_rotation_deg, exact.refused, kTrials,
      ls.median_origin_mm);
  EXPECT_GE(exact.median_origin_mm, 0.95 * ls.median_origin_mm);
  EXPECT_LT(exact.median_origin_mm, 3.0 * ls.median_origin_mm);
  // Random 4-point sets are often flat tetrahedra: about a fifth are refused as
  // nearly coplanar (< 5 % thickness), which least squares does not need.
  EXPECT_GT(exact.refused, 0);
  EXPECT_LT(exact.refused, kTrials / 3);
}

// robots.md §2: near-collinear sets blow up (25 mm seen with 3 points).
TEST(CalibrationTest, NearCollinearTripleIsRefusedAndWouldBlowUp) {
  std::mt19937_64 rng(26);
  std::normal_distribution<double> noise(0.0, 0.1);
  CalibrationOptions permissive;
  permissive.min_thickness_mm = 0.0;
  permissive.min_relative_thickness = 0.0;
  std::vector<double> errors_mm;
  for (int t = 0; t < 200; ++t) {
    const Eigen::Isometry3d X_SM = RandomCell(rng);
    const Eigen::Vector3d a(600, -400, 0), b(600, 400, 0), c(600, 0, 2.0);
    Points pm = {a, b, c}, ps(3);
    for (std::size_t i = 0; i < 3; ++i) {
      ps[i] =
          X_SM * pm[i] + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      pm[i] += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    }
    const InvalidArgument e =
        CatchInvalid([&] { CalibrateRobotsLeastSquares(pm, ps); });
    EXPECT_EQ(e.field(), "master_points_mm");
    EXPECT_TRUE(Contains(e, "nearly collinear")) << e.what();
    EXPECT_TRUE(Contains(e, "wide triangle")) << e.what();
    const RobotCalibration r = CalibrateRobotsLeastSquares(pm, ps, permissive);
    errors_mm.push_back((r.X_SM.translation() - X_SM.translation()).norm());
  }
  std::nth_element(errors_mm.begin(), errors_mm.begin() + 100, errors_mm.end());
  std::printf(
      "near-collinear triple (2 mm off the line), if accepted: median "
      "origin error %.1f mm\n",
      errors_mm[100]);
  EXPECT_GT(errors_mm[100], 5.0);
}

TEST(CalibrationTest, CoplanarFourPointsRefusedByExactButFineForLeastSquares) {
  std::mt19937_64 rng(27);
  const Eigen::Isometry3d X_SM = RandomCell(rng);
  Points pm = {
      {600, -300, -300}, {600, 300, -300}, {600, 300, 300}, {600.5, -300, 300}};
  Points ps;
  for (const Eigen::Vector3d& p : pm) ps.push_back(X_SM * p);
  const InvalidArgument e =
      CatchInvalid([&] { CalibrateRobotsExact4Point(pm, ps); });
  EXPECT_EQ(e.field(), "master_points_mm");
  EXPECT_TRUE(Contains(e, "nearly coplanar")) << e.what();
  EXPECT_TRUE(Contains(e, "least-squares")) << e.what();
  const RobotCalibration c = CalibrateRobotsLeastSquares(pm, ps);
  ExpectPoseNear(c.X_SM, X_SM, 1e-8, 1e-11);
}

TEST(CalibrationTest, RefusesMalformedInput) {
  std::mt19937_64 rng(28);
  const Eigen::Isometry3d X_SM = RandomCell(rng);
  Points pm, ps;
  MakePairs(rng, X_SM, Eigen::Vector3d(800, 0, 0), 5, 0.0, pm, ps);

  Points fewer_S(ps.begin(), ps.end() - 1);
  InvalidArgument e =
      CatchInvalid([&] { CalibrateRobotsLeastSquares(pm, fewer_S); });
  EXPECT_EQ(e.field(), "slave_points_mm");
  EXPECT_TRUE(Contains(e, "5 master points and 4 slave points")) << e.what();

  Points two_M(pm.begin(), pm.begin() + 2), two_S(ps.begin(), ps.begin() + 2);
  e = CatchInvalid([&] { CalibrateRobotsLeastSquares(two_M, two_S); });
  EXPECT_TRUE(Contains(e, "at least 3 point pairs, got 2")) << e.what();

  e = CatchInvalid([&] { CalibrateRobotsExact4Point(pm, ps); });
  EXPECT_TRUE(Contains(e, "exactly 4")) << e.what();

  Points nan_M = pm;
  nan_M[1].y() = std::nan("");
  e = CatchInvalid([&] { CalibrateRobotsLeastSquares(nan_M, ps); });
  EXPECT_EQ(e.field(), "master_points_mm[1]");
  EXPECT_TRUE(Contains(e, "non-finite")) << e.what();

  Points inf_S = ps;
  inf_S[4].z() = INFINITY;
  e = CatchInvalid([&] { CalibrateRobotsLeastSquares(pm, inf_S); });
  EXPECT_EQ(e.field(), "slave_points_mm[4]");

  Points duplicate_M = pm;
  duplicate_M[3] = duplicate_M[0] + Eigen::Vector3d(0.2, 0, 0);
  e = CatchInvalid([&] { CalibrateRobotsLeastSquares(duplicate_M, ps); });
  EXPECT_EQ(e.field(), "master_points_mm[3]");
  EXPECT_TRUE(Contains(e, "points 0 and 3 coincide")) << e.what();

  CalibrationOptions small;
  small.max_points = 4;
  e = CatchInvalid([&] { CalibrateRobotsLeastSquares(pm, ps, small); });
  EXPECT_TRUE(Contains(e, "at most 4")) << e.what();

  // Tiny but well-shaped sets fail the absolute spread.
  Points tiny_M = {{0, 0, 0}, {5, 0, 0}, {0, 5, 0}}, tiny_S = tiny_M;
  e = CatchInvalid([&] { CalibrateRobotsLeastSquares(tiny_M, tiny_S); });
  EXPECT_TRUE(Contains(e, "nearly collinear")) << e.what();
}

// Eq. 5–7.
TEST(CalibrationTest, WorkpieceFrameFromThreePoints) {
  std::mt19937_64 rng(29);
  std::uniform_real_distribution<double> along(50.0, 500.0), slant(-300, 300);
  for (int t = 0; t < 500; ++t) {
    const Eigen::Isometry3d X_MW =
        MakeIsometry(RandomRotation(rng), 1000.0 * RandomUnit(rng));
    const Eigen::Vector3d x = X_MW.linear().col(0), y = X_MW.linear().col(1);
    const Eigen::Vector3d origin = X_MW.translation();
    const Eigen::Vector3d x_point = origin + along(rng) * x;
    // Any point of the xy plane on the +y side: Eq. 5 does not need y' ⟂ x.
    const Eigen::Vector3d xy_point = origin + slant(rng) * x + along(rng) * y;
    const Eigen::Isometry3d found =
        WorkpieceFrameFromPoints(origin, x_point, xy_point);
    ExpectPoseNear(found, X_MW, 1e-9, 1e-12);
    EXPECT_TRUE(IsRotation(found.linear(), 1e-12));
  }
}

// Eq. 8–9: measuring with one robot and mapping through X_SM is the same as
// measuring with the other.
TEST(CalibrationTest, WorkpieceInOtherBaseEq8And9) {
  std::mt19937_64 rng(30);
  for (int t = 0; t < 100; ++t) {
    const Eigen::Isometry3d X_SM = RandomCell(rng);
    const Eigen::Vector3d o_M(900, 100, 200), x_M(1100, 120, 190),
        y_M(920, 300, 240);
    const Eigen::Isometry3d X_MW = WorkpieceFrameFromPoints(o_M, x_M, y_M);
    const Eigen::Isometry3d X_SW_measured =
        WorkpieceFrameFromPoints(X_SM * o_M, X_SM * x_M, X_SM * y_M);
    ExpectPoseNear(WorkpieceInSlave(X_SM, X_MW), X_SW_measured, 1e-9, 1e-12);
    ExpectPoseNear(WorkpieceInMaster(X_SM, X_SW_measured), X_MW, 1e-9, 1e-12);
  }
}

TEST(CalibrationTest, WorkpieceRefusesDegenerateTriples) {
  const Eigen::Vector3d o(0, 0, 0), x(200, 0, 0), y(0, 150, 0);
  InvalidArgument e = CatchInvalid([&] { WorkpieceFrameFromPoints(o, o, y); });
  EXPECT_EQ(e.field(), "x_point_mm");
  EXPECT_TRUE(Contains(e, "from the origin point")) << e.what();
  e = CatchInvalid(
      [&] { WorkpieceFrameFromPoints(o, x, Eigen::Vector3d(0, 3, 0)); });
  EXPECT_EQ(e.field(), "xy_point_mm");
  e = CatchInvalid(
      [&] { WorkpieceFrameFromPoints(o, x, Eigen::Vector3d(400, 10, 0)); });
  EXPECT_EQ(e.field(), "xy_point_mm");
  EXPECT_TRUE(Contains(e, "nearly collinear")) << e.what();
  e = CatchInvalid(
      [&] { WorkpieceFrameFromPoints(o, x, Eigen::Vector3d(-400, -10, 0)); });
  EXPECT_TRUE(Contains(e, "nearly collinear")) << e.what();
  e = CatchInvalid([&] {
    WorkpieceFrameFromPoints(Eigen::Vector3d(std::nan(""), 0, 0), x, y);
  });
  EXPECT_EQ(e.field(), "origin_mm");
  // 10° off the x axis is accepted.
  const Eigen::Isometry3d X = WorkpieceFrameFromPoints(
      o, x, Eigen::Vector3d(std::cos(0.1745), std::sin(0.1745), 0) * 300.0);
  EXPECT_TRUE(X.linear().isIdentity(1e-12));
}

}  // namespace
}  // namespace utcell::geometry
