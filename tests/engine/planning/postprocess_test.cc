#include "engine/planning/postprocess.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "engine/core/errors.h"
#include "engine/geometry/euler.h"
#include "engine/geometry/frames.h"

namespace utcell::planning {
namespace {

using geometry::kPi;

// A surface point and its unit outward normal at parameters (u, v), mm.
using Surface = std::function<CamPoint(double u, double v)>;

struct Raster {
  std::vector<CamPoint> points;
  std::vector<int> line;  // scan line of each point, −1 for the steps between
};

// A zig-zag raster: lines along u at v = v0 + k·step, alternating direction,
// and `step_points` intermediate points on each move between lines.
Raster ZigZag(const Surface& surface, double u_length, double sample_pitch,
              int lines, double step_pitch, int step_points) {
  Raster raster;
  const int samples = static_cast<int>(std::round(u_length / sample_pitch));
  for (int k = 0; k < lines; ++k) {
    const double v = k * step_pitch;
    for (int s = 0; s <= samples; ++s) {
      const double u = (k % 2 == 0 ? s : samples - s) * sample_pitch;
      raster.points.push_back(surface(u, v));
      raster.line.push_back(k);
    }
    if (k + 1 < lines) {
      const double u = k % 2 == 0 ? u_length : 0.0;
      for (int j = 1; j <= step_points; ++j) {
        raster.points.push_back(
            surface(u, v + step_pitch * j / (step_points + 1)));
        raster.line.push_back(-1);
      }
    }
  }
  return raster;
}

// Seed 000 §4.2: a cylinder of 250 mm outer diameter, axis along W x; the lines
// run along the axis and step around the circumference.
Surface Cylinder(double radius_mm) {
  return [radius_mm](double u, double v) {
    const double phi = v / radius_mm;  // arc length → angle
    const Eigen::Vector3d n(0.0, std::cos(phi), std::sin(phi));
    return CamPoint{Eigen::Vector3d(u, 0, 0) + radius_mm * n, n};
  };
}

// A doubly curved bump z = h·exp(−(x² + y²)/w²) seen through a rigid motion, so
// neither the path nor the normals are aligned with W.
Surface Bump(const Eigen::Isometry3d& X_WB, double height_mm, double width_mm) {
  return [X_WB, height_mm, width_mm](double u, double v) {
    const double x = u - 150.0, y = v - 100.0;
    const double w2 = width_mm * width_mm;
    const double z = height_mm * std::exp(-(x * x + y * y) / w2);
    const Eigen::Vector3d n =
        Eigen::Vector3d(2 * x * z / w2, 2 * y * z / w2, 1.0).normalized();
    return CamPoint{X_WB * Eigen::Vector3d(x, y, z), X_WB.linear() * n};
  };
}

void ExpectValidFrames(const std::vector<CamPoint>& points,
                       const std::vector<PointFrame>& frames) {
  ASSERT_EQ(points.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const Eigen::Matrix3d& R = frames[i].R_WP;
    ASSERT_TRUE(geometry::IsRotation(R, 1e-12)) << "point " << i;
    ASSERT_LT((R.col(2) - points[i].n_W).norm(), 1e-15) << "point " << i;
    ASSERT_LT(std::abs(R.col(0).dot(R.col(2))), 1e-14);
    ASSERT_EQ(frames[i].p_WP, points[i].p_W);
    // Eq. 15–21: the Euler angles describe the same rotation.
    ASSERT_LT((geometry::RotationFromEulerXyz(frames[i].euler) - R)
                  .cwiseAbs()
                  .maxCoeff(),
              1e-12)
        << "point " << i;
  }
}

// Eq. 10–14 for one point, written as in the paper.
TEST(PostprocessTest, Eq10To14OnTwoPoints) {
  const Eigen::Vector3d b(10, 20, 30), c(13, 24, 30.5);
  const Eigen::Vector3d t = Eigen::Vector3d(0.1, -0.2, 1.0).normalized();
  const std::vector<CamPoint> points = {{b, t}, {c, t}};
  PostprocessSummary summary;
  const std::vector<PointFrame> frames =
      PostprocessTrajectory(points, {}, &summary);
  const Eigen::Vector3d ox_virtual = c - b;                      // Eq. 10
  const Eigen::Vector3d oz = t;                                  // Eq. 11
  const Eigen::Vector3d oy = oz.cross(ox_virtual).normalized();  // Eq. 12
  const Eigen::Vector3d ox = oy.cross(oz);                       // Eq. 13
  for (const PointFrame& f : frames) {
    EXPECT_LT((f.R_WP.col(0) - ox).norm(), 1e-15);  // Eq. 14: n, o, t columns
    EXPECT_LT((f.R_WP.col(1) - oy).norm(), 1e-15);
    EXPECT_LT((f.R_WP.col(2) - oz).norm(), 1e-15);
  }
  EXPECT_LT((summary.reference_direction_W - ox_virtual.normalized()).norm(),
            1e-15);
  EXPECT_EQ(summary.fallback_count, 0u);
  EXPECT_EQ(summary.first_fallback_index, 2u);
  ExpectValidFrames(points, frames);
}

// A flat plate, normal +Z, lines along +X: X = +X of W everywhere, R = I,
// Euler angles zero; without the constraint the return lines turn X to −X.
TEST(PostprocessTest, FlatPlateZigZag) {
  const Surface plate = [](double u, double v) {
    return CamPoint{Eigen::Vector3d(u, v, 0), Eigen::Vector3d::UnitZ()};
  };
  // Seed 000 §4.1: 100 mm × 200 mm, step pitch 10 mm, sampling pitch 0.75 mm.
  const Raster r = ZigZag(plate, 200.0, 0.75, 11, 10.0, 3);
  const std::vector<PointFrame> on = PostprocessTrajectory(r.points);
  ExpectValidFrames(r.points, on);
  for (const PointFrame& f : on) {
    ASSERT_TRUE(f.R_WP.isIdentity(1e-15));
    ASSERT_EQ(f.euler.alpha_rad, 0.0);
    ASSERT_EQ(f.euler.beta_rad, 0.0);
    ASSERT_EQ(f.euler.gamma_rad, 0.0);
  }
  const std::vector<PointFrame> off =
      PostprocessTrajectory(r.points, {.x_axis_constraint = false});
  ExpectValidFrames(r.points, off);
  for (std::size_t i = 0; i + 1 < r.points.size(); ++i) {
    if (r.line[i] < 0 || r.line[i] != r.line[i + 1]) continue;
    const double expected = r.line[i] % 2 == 0 ? 1.0 : -1.0;
    ASSERT_NEAR(off[i].R_WP(0, 0), expected, 1e-12) << "point " << i;
    ASSERT_NEAR(std::abs(off[i].euler.gamma_rad), expected > 0 ? 0.0 : kPi,
                1e-12);
  }
}

// Seed 000 §4.2: lines along the axis of the 250 mm cylinder, step pitch 15 mm,
// sampling pitch 2 mm. The constraint keeps every X on the axis, so the
// extension arm stays parallel to the rotary axis.
TEST(PostprocessTest, CylinderLinesAlongAxisKeepXOnTheAxis) {
  const Raster r = ZigZag(Cylinder(125.0), 300.0, 2.0, 12, 15.0, 2);
  PostprocessSummary summary;
  const std::vector<PointFrame> on =
      PostprocessTrajectory(r.points, {}, &summary);
  ExpectValidFrames(r.points, on);
  EXPECT_EQ(summary.fallback_count, 0u);
  for (const PointFrame& f : on) {
    ASSERT_LT((f.R_WP.col(0) - Eigen::Vector3d::UnitX()).norm(), 1e-12);
  }
  const std::vector<PointFrame> off =
      PostprocessTrajectory(r.points, {.x_axis_constraint = false});
  std::size_t reversed = 0;
  for (std::size_t i = 0; i < off.size(); ++i) {
    if (r.line[i] >= 0 && off[i].R_WP(0, 0) < -0.999) ++reversed;
  }
  EXPECT_GT(reversed, r.points.size() / 3);  // the odd lines, 6 of 12
}

// Property test: random rigid placements of a zig-zag over a doubly curved
// bump, where the first motion is not in every tangent plane.
TEST(PostprocessTest, RandomCurvedZigZagProperties) {
  std::mt19937_64 rng(40);
  std::normal_distribution<double> normal;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng),
                               normal(rng));
    const Eigen::Isometry3d X_WB = geometry::MakeIsometry(
        q.normalized().toRotationMatrix(),
        Eigen::Vector3d(normal(rng), normal(rng), normal(rng)) * 500.0);
    const Raster r = ZigZag(Bump(X_WB, 60.0, 90.0), 300.0, 3.0, 15, 14.0, 2);
    PostprocessSummary summary;
    const std::vector<PointFrame> on =
        PostprocessTrajectory(r.points, {}, &summary);
    ExpectValidFrames(r.points, on);
    const Eigen::Vector3d d0 = summary.reference_direction_W;
    EXPECT_LT((d0 - (r.points[1].p_W - r.points[0].p_W).normalized()).norm(),
              1e-15);
    EXPECT_EQ(summary.fallback_count, 0u);
    for (std::size_t i = 0; i < on.size(); ++i) {
      ASSERT_GT(on[i].R_WP.col(0).dot(d0), 0.0)
          << "trial " << trial << " point " << i;
    }
    // Minimal change: between neighbours the frame turns no more than the
    // normal does plus a fraction of it (the projection's own turn), never by
    // a flip about the tool axis — also across the line ends.
    for (std::size_t i = 0; i + 1 < on.size(); ++i) {
      const double frame_turn =
          geometry::AngleBetween(on[i].R_WP, on[i + 1].R_WP);
      const double normal_turn = std::acos(
          std::clamp(r.points[i].n_W.dot(r.points[i + 1].n_W), -1.0, 1.0));
      ASSERT_LT(frame_turn, 2.0 * normal_turn + 1e-9) << "point " << i;
    }

    const std::vector<PointFrame> off =
        PostprocessTrajectory(r.points, {.x_axis_constraint = false});
    ExpectValidFrames(r.points, off);
    std::size_t against = 0, along_lines = 0;
    double largest_turn = 0.0;
    for (std::size_t i = 0; i + 1 < off.size(); ++i) {
      largest_turn = std::max(
          largest_turn, geometry::AngleBetween(off[i].R_WP, off[i + 1].R_WP));
      if (r.line[i] < 0 || r.line[i] != r.line[i + 1]) continue;
      ++along_lines;
      const bool forward = r.line[i] % 2 == 0;
      const double x_dot_d0 = off[i].R_WP.col(0).dot(d0);
      if (!forward) {
        ASSERT_LT(x_dot_d0, 0.0) << "return line, point " << i;
        ++against;
      } else {
        ASSERT_GT(x_dot_d0, 0.0) << "forward line, point " << i;
      }
    }
    EXPECT_GT(against, along_lines / 3);
    EXPECT_GT(largest_turn, 0.4 * kPi);  // quarter turns at each line end
  }
}

// The streaming form reads points where they are and hands each frame over
// once, in order: the same frames as the array form, with the constraint and
// without; an empty path is refused the same way.
TEST(PostprocessTest, StreamingGivesTheArrayFormsFrames) {
  const Raster r = ZigZag(Cylinder(125.0), 40.0, 2.0, 5, 15.0, 2);
  for (const bool constraint : {true, false}) {
    const PostprocessOptions options{.x_axis_constraint = constraint};
    PostprocessSummary array_summary;
    const std::vector<PointFrame> expected =
        PostprocessTrajectory(r.points, options, &array_summary);
    std::vector<PointFrame> streamed;
    std::size_t asked_beyond = 0;
    const PostprocessSummary summary = PostprocessTrajectory(
        r.points.size(),
        [&](std::size_t i) {
          if (i >= r.points.size()) ++asked_beyond;
          return r.points.at(i);
        },
        options,
        [&](std::size_t i, const PointFrame& frame) {
          ASSERT_EQ(i, streamed.size());
          streamed.push_back(frame);
        });
    EXPECT_EQ(asked_beyond, 0u);
    ASSERT_EQ(streamed.size(), expected.size());
    for (std::size_t i = 0; i < expected.size(); ++i) {
      EXPECT_TRUE(streamed[i].R_WP == expected[i].R_WP) << i;
      EXPECT_TRUE(streamed[i].p_WP == expected[i].p_WP) << i;
    }
    EXPECT_EQ(summary.euler_singular_count, array_summary.euler_singular_count);
    EXPECT_EQ(summary.fallback_count, array_summary.fallback_count);
  }
  EXPECT_THROW(PostprocessTrajectory(
                   0, [](std::size_t) { return CamPoint{}; }, {},
                   [](std::size_t, const PointFrame&) {}),
               InvalidArgument);
}

TEST(PostprocessTest, RepeatedPointsDoNotChangeTheFrames) {
  const Raster r = ZigZag(Cylinder(125.0), 40.0, 2.0, 3, 15.0, 1);
  std::vector<CamPoint> repeated;
  std::vector<std::size_t> source;
  for (std::size_t i = 0; i < r.points.size(); ++i) {
    const int copies = (i == 0 || i % 7 == 3) ? 3 : 1;
    for (int c = 0; c < copies; ++c) {
      repeated.push_back(r.points[i]);
      source.push_back(i);
    }
  }
  for (const bool constraint : {true, false}) {
    const std::vector<PointFrame> plain =
        PostprocessTrajectory(r.points, {.x_axis_constraint = constraint});
    const std::vector<PointFrame> with_repeats =
        PostprocessTrajectory(repeated, {.x_axis_constraint = constraint});
    ExpectValidFrames(repeated, with_repeats);
    for (std::size_t j = 0; j < repeated.size(); ++j) {
      // Without the constraint a copy followed by another copy has no motion
      // ahead and keeps the motion before it; the last copy moves on as the
      // plain point does.
      const bool last_copy =
          j + 1 == repeated.size() || source[j + 1] != source[j];
      if (!constraint && !last_copy) continue;
      ASSERT_LT((with_repeats[j].R_WP - plain[source[j]].R_WP).norm(), 1e-12)
          << "point " << j << " constraint " << constraint;
    }
  }
}

// The tool axis tilts from +Z to +X while moving along +X: at the last point
// the initial motion is the normal itself, so X comes from the previous point.
TEST(PostprocessTest, MotionParallelToNormalFallsBackToPreviousX) {
  std::vector<CamPoint> points;
  for (int i = 0; i <= 90; ++i) {
    const double theta = i * kPi / 180.0;
    points.push_back({Eigen::Vector3d(i, 0, 0),
                      Eigen::Vector3d(std::sin(theta), 0, std::cos(theta))});
  }
  points.back().n_W = Eigen::Vector3d::UnitX();  // exactly
  PostprocessSummary summary;
  const std::vector<PointFrame> frames =
      PostprocessTrajectory(points, {}, &summary);
  ExpectValidFrames(points, frames);
  EXPECT_EQ(summary.fallback_count, 1u);
  EXPECT_EQ(summary.first_fallback_index, 90u);
  EXPECT_LT((frames[90].R_WP.col(0) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-12);
  // Eq. 20–21: the tool axis along +X of W is gimbal lock.
  EXPECT_EQ(summary.euler_singular_count, 1u);
  EXPECT_EQ(frames[90].euler.alpha_rad, 0.0);
  EXPECT_DOUBLE_EQ(frames[90].euler.beta_rad, kPi / 2);
}

TEST(PostprocessTest, FirstPointNormalAlongMotionGetsAPerpendicularX) {
  const std::vector<CamPoint> points = {
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitX()},
      {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d::UnitZ()}};
  PostprocessSummary summary;
  const std::vector<PointFrame> frames =
      PostprocessTrajectory(points, {}, &summary);
  ExpectValidFrames(points, frames);
  EXPECT_EQ(summary.fallback_count, 1u);
  EXPECT_EQ(summary.first_fallback_index, 0u);
  EXPECT_TRUE(frames[1].R_WP.isIdentity(1e-15));
}

TEST(PostprocessTest, RefusesInputWithoutMotion) {
  const auto expect_invalid = [](std::span<const CamPoint> points,
                                 std::size_t out_size, const char* text) {
    std::vector<PointFrame> out(out_size);
    try {
      PostprocessTrajectory(points, {}, out);
      ADD_FAILURE() << "accepted";
    } catch (const InvalidArgument& e) {
      EXPECT_EQ(e.field(), "points");
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos)
          << e.what();
    }
  };
  const CamPoint p{Eigen::Vector3d(1, 2, 3), Eigen::Vector3d::UnitZ()};
  expect_invalid({}, 0, "empty");
  const std::vector<CamPoint> one = {p};
  expect_invalid(one, 1, "a single point");
  const std::vector<CamPoint> same = {p, p, p};
  expect_invalid(same, 3, "all 3 points coincide");
  const std::vector<CamPoint> two = {
      p, {Eigen::Vector3d(2, 2, 3), Eigen::Vector3d::UnitZ()}};
  expect_invalid(two, 3, "holds 3 frames for 2 points");
}

TEST(PostprocessTest, ConstraintOffLastPointKeepsLastMotion) {
  const std::vector<CamPoint> points = {
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d::UnitZ()},
      {Eigen::Vector3d(0, 5, 0), Eigen::Vector3d::UnitZ()},
      {Eigen::Vector3d(0, 10, 0), Eigen::Vector3d::UnitZ()}};
  const std::vector<PointFrame> frames =
      PostprocessTrajectory(points, {.x_axis_constraint = false});
  for (const PointFrame& f : frames) {
    EXPECT_LT((f.R_WP.col(0) - Eigen::Vector3d::UnitY()).norm(), 1e-15);
    EXPECT_NEAR(f.euler.gamma_rad, kPi / 2, 1e-15);
  }
}

}  // namespace
}  // namespace utcell::planning
