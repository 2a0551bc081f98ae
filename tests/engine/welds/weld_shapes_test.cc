#include "engine/welds/weld_shapes.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "engine/core/errors.h"

namespace utcell::welds {
namespace {

const BranchWeld kBranch{
    .r1_mm = 300.0, .r2_mm = 350.0, .z0k_mm = -800.0, .gamma_rad = 0.4};

// Distance of p from V2's surface (axis along (−sin γ, cos γ, 0) at z0k).
double OffV2(const BranchWeld& w, const Eigen::Vector3d& p) {
  const double xl =
      std::cos(w.gamma_rad) * p.x() + std::sin(w.gamma_rad) * p.y();
  return std::hypot(xl, p.z() - w.z0k_mm) - w.r2_mm;
}

void ExpectDerivatives(const Curve& c, double u, double tol) {
  const double h = 1e-5;
  const CurvePoint p = c.eval(u), pp = c.eval(u + h), pm = c.eval(u - h);
  EXPECT_LT(((pp.p - pm.p) / (2 * h) - p.dp).norm(), tol * (1 + p.dp.norm()));
  EXPECT_LT(((pp.dp - pm.dp) / (2 * h) - p.ddp).norm(),
            tol * (1 + p.ddp.norm()));
  EXPECT_NEAR(p.normal.norm(), 1.0, 1e-12);
  EXPECT_NEAR(p.normal.dot(p.dp), 0.0, 1e-9 * p.dp.norm());
}

TEST(WeldShapesTest, BranchWeldLiesOnBothPipes) {
  const Curve c = WeldCurve(kBranch);
  for (double phi = 0.0; phi < 6.3; phi += 0.05) {
    const Eigen::Vector3d p = c.eval(phi).p;
    EXPECT_NEAR(std::hypot(p.x(), p.y()), kBranch.r1_mm, 1e-9);
    EXPECT_NEAR(OffV2(kBranch, p), 0.0, 1e-9);
    ExpectDerivatives(c, phi, 1e-5);
  }
}

TEST(WeldShapesTest, SweepEllipsesLieOnTheMainPipeInTheirPlane) {
  for (double phi : {0.0, 0.7, 1.5, 2.2, 3.3, 4.9}) {
    const Curve e = SweepCurve(kBranch, phi);
    const double psi0 = SweepStart(kBranch, phi);
    // Starts on the weld.
    EXPECT_LT((e.eval(psi0).p - WeldCurve(kBranch).eval(phi).p).norm(), 1e-9);
    const Eigen::Vector3d dir(std::cos(phi + kBranch.gamma_rad),
                              std::sin(phi + kBranch.gamma_rad), 0.0);
    for (double psi = psi0; psi < psi0 + 0.3; psi += 0.03) {
      const Eigen::Vector3d p = e.eval(psi).p;
      EXPECT_NEAR(OffV2(kBranch, p), 0.0, 1e-8);
      EXPECT_NEAR((p - p.dot(dir) * dir).head<2>().norm(), 0.0,
                  1e-9);  // in plane
      ExpectDerivatives(e, psi, 1e-5);
      // Runs away from V1.
      EXPECT_GE(std::hypot(p.x(), p.y()), kBranch.r1_mm - 1e-9);
    }
  }
}

TEST(WeldShapesTest, ElbowSweepFollowsTheMeridian) {
  const ElbowWeld w{.radius_mm = 100.0,
                    .bend_radius_mm = 300.0,
                    .z_mm = 50.0,
                    .bend_azimuth_rad = 0.3};
  for (double u : {0.0, 0.3, 1.8, 3.4}) {
    const Curve m = SweepCurve(w, u);
    EXPECT_LT((m.eval(0.0).p - WeldCurve(w).eval(u).p).norm(), 1e-9);
    const Eigen::Vector3d eb(std::cos(w.bend_azimuth_rad),
                             std::sin(w.bend_azimuth_rad), 0.0);
    const Eigen::Vector3d centre =
        w.bend_radius_mm * eb + Eigen::Vector3d(0, 0, w.z_mm);
    const Eigen::Vector3d axis = Eigen::Vector3d::UnitZ().cross(eb);
    for (double v = 1.0; v < 200.0; v += 13.0) {
      const CurvePoint p = m.eval(v);
      // On the torus: distance from the bend circle equals the pipe radius.
      const Eigen::Vector3d d = p.p - centre;
      const double along = d.dot(axis);
      const double in_plane = (d - along * axis).norm();
      EXPECT_NEAR(std::hypot(in_plane - w.bend_radius_mm, along), w.radius_mm,
                  1e-9);
      EXPECT_NEAR(p.dp.norm(), 1.0, 1e-12);  // natural parameter
      ExpectDerivatives(m, v, 1e-5);
    }
    // Natural arc length: 100 mm of parameter is 100 mm of curve.
    EXPECT_NEAR(ArcLength(m, 5.0, 105.0), 100.0, 1e-9);
  }
}

TEST(WeldShapesTest, NaturalWeldsHaveUnitOrRadiusSpeed) {
  const CircumferentialWeld c{.radius_mm = 250.0, .z_mm = -300.0};
  EXPECT_NEAR(ArcLength(WeldCurve(c), 0.0, 2 * M_PI), 2 * M_PI * 250.0, 1e-8);
  const LongitudinalWeld l{.radius_mm = 200.0,
                           .azimuth_rad = 1.0,
                           .z_start_mm = -600.0,
                           .length_mm = 400.0};
  EXPECT_NEAR(ArcLength(WeldCurve(l), 0.0, 400.0), 400.0, 1e-9);
  EXPECT_NEAR(ArcLength(SweepCurve(l, 10.0), 0.0, 50.0), 50.0, 1e-9);
  ExpectDerivatives(SweepCurve(l, 10.0), 20.0, 1e-5);
}

TEST(WeldShapesTest, InvalidGeometryNamesTheField) {
  try {
    ValidateWeld(BranchWeld{.r1_mm = 400.0, .r2_mm = 350.0});
    FAIL();
  } catch (const utcell::InvalidArgument& e) {
    EXPECT_EQ(e.field(), "weld.r1_mm");
  }
  EXPECT_THROW(ValidateWeld(CircumferentialWeld{.radius_mm = -1.0}),
               utcell::InvalidArgument);
  EXPECT_THROW(
      ValidateWeld(ElbowWeld{.radius_mm = 100.0, .bend_radius_mm = 90.0}),
      utcell::InvalidArgument);
  EXPECT_THROW(
      ValidateWeld(LongitudinalWeld{.radius_mm = 100.0, .length_mm = 0.0}),
      utcell::InvalidArgument);
}

}  // namespace
}  // namespace utcell::welds
