#include "engine/cell/clearance.h"

#include <algorithm>
#include <cassert>

#include "engine/cell/mesh_wall.h"
#include "engine/kinematics/opw.h"

namespace utcell::cell {
namespace {

constexpr double kBig = 1e300;  // no clearance found yet

}  // namespace

// A part whose bound cannot beat the least so far (of the parts before it, or
// `best`) is not computed exactly.
double CapsulePartBounded(const Capsule& c, const PartGeometry& g,
                          double best) {
  const double whole = CapsuleAabbLowerBound(c, g.bounds_W);
  if (whole >= best) return whole;
  double d = kBig;  // exact parts, and the bounds of those skipped
  for (const Aabb& box : g.boxes_W) {
    const double bound = CapsuleAabbLowerBound(c, box);
    d = bound >= std::min(d, best) ? std::min(d, bound)
                                   : std::min(d, CapsuleAabbClearance(c, box));
  }
  if (g.has_tube) {
    const double bound = CapsuleTubeLowerBound(c, g.tube_W);
    d = bound >= std::min(d, best)
            ? std::min(d, bound)
            : std::min(d, CapsuleTubeClearance(c, g.tube_W));
  }
  if (g.mesh_wall) {
    // The wall's box is the whole part's: `whole` bounded it already.
    d = std::min(d, g.mesh_wall->CapsuleClearance(c, std::min(d, best)));
  }
  return std::max(d, whole);
}

double CapsulePart(const Capsule& c, const PartGeometry& g, double best) {
  return std::min(best, CapsulePartBounded(c, g, best));
}

Capsule Transformed(const Eigen::Isometry3d& X, const Capsule& c) {
  return {X * c.a, X * c.b, c.radius_mm};
}

int RobotCapsules(const CellModel& cell, Robot robot,
                  const kinematics::Joints& q,
                  std::array<Capsule, kMaxRobotCapsules>* out) {
  const bool master = robot == Robot::kMaster;
  const kinematics::OpwModel& m = master ? cell.master : cell.slave;
  const ToolModel& tool = master ? cell.master_tool : cell.slave_tool;
  const Eigen::Isometry3d& X_CB = master ? cell.X_CM : cell.X_CS;
  // The flange and the wrist centre from one sine and cosine per angle (the
  // same bits as ForwardKinematics and ArmCapsules's own).
  const kinematics::FlangeAndWrist pose =
      kinematics::ForwardKinematicsAndWrist(m, q);
  std::array<Capsule, kArmCapsules> links;
  ArmCapsules(m, master ? cell.master_geometry : cell.slave_geometry, X_CB,
              pose, &links);
  for (int i = 0; i < kArmCapsules; ++i) (*out)[i] = links[i];
  const Eigen::Isometry3d X_CF = X_CB * pose.X_BF;
  const int nt =
      std::min<int>(kMaxToolCapsules, static_cast<int>(tool.capsules_F.size()));
  assert(static_cast<int>(tool.capsules_F.size()) <= kMaxToolCapsules);
  for (int i = 0; i < nt; ++i) {
    (*out)[kArmCapsules + i] = Transformed(X_CF, tool.capsules_F[i]);
  }
  return kArmCapsules + nt;
}

double RobotPartClearance(const CellModel& cell, Robot robot,
                          const Eigen::Isometry3d& X_CW,
                          const kinematics::Joints& q) {
  std::array<Capsule, kMaxRobotCapsules> caps;
  const int n = RobotCapsules(cell, robot, q, &caps);
  const Eigen::Isometry3d X_WC = X_CW.inverse();
  const PartGeometry& part = cell.part_geometry;
  double best = kBig;
  // Tool first: it is nearest the part, and a small `best` early lets the
  // bounds skip most arm links.
  for (int i = n - 1; i >= 0; --i) {
    best = CapsulePart(Transformed(X_WC, caps[i]), part, best);
  }
  return best;
}

}  // namespace utcell::cell
