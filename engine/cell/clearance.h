#pragma once

// How close a robot of the cell comes to the part: its links' and tool's
// capsules (cell.h, collision.h) against the part's boxes or tube shell.
// The pairing chooses IK branches by it; the checks (checks.h) report it.

#include <Eigen/Geometry>
#include <array>

#include "engine/cell/cell.h"
#include "engine/cell/collision.h"
#include "engine/kinematics/opw.h"

namespace utcell::cell {

/// Capsules of one robot (links then tool) in C at joints q. Never throws.
inline constexpr int kMaxToolCapsules = 4;
inline constexpr int kMaxRobotCapsules = kArmCapsules + kMaxToolCapsules;
int RobotCapsules(const CellModel& cell, Robot robot,
                  const kinematics::Joints& q,
                  std::array<Capsule, kMaxRobotCapsules>* out);

/// Smallest clearance (mm) between a robot (links and tool) and the part
/// placed at X_CW. Never throws.
double RobotPartClearance(const CellModel& cell, Robot robot,
                          const Eigen::Isometry3d& X_CW,
                          const kinematics::Joints& q);

/// The capsule `c` moved by X.
Capsule Transformed(const Eigen::Isometry3d& X, const Capsule& c);

/// The capsule's clearance (mm, in W) to the part where it is below `best`;
/// elsewhere a lower bound on it that is ≥ best, for the bounds the checks
/// carry to the next points. Never throws.
double CapsulePartBounded(const Capsule& c, const PartGeometry& g, double best);

/// Clearance (mm) of one capsule (in W) to the part, or `best` where it
/// cannot beat it. Never throws.
double CapsulePart(const Capsule& c, const PartGeometry& g, double best);

}  // namespace utcell::cell
