#pragma once

// The joints a VAL3 run's moves ask of an arm: each pointRx target (the TCP
// in its father frame, with its configuration) through the arm's inverse
// kinematics on the branch its configuration names, as the controller
// resolves a point; a jointRx target as it is. The first step from
// uploaded programs to what the emulated controllers execute.

#include <cstddef>
#include <vector>

#include "engine/kinematics/opw.h"
#include "engine/programs/val3_path.h"
#include "engine/programs/val3_reader.h"

namespace utcell::programs {

/// The controller joints (rad) of every move of `path` (a path of `app`),
/// in order. A point's father is world[0] (the arm's base here, as the
/// export writes it) or a frame of the data whose father is world[0]; its
/// tool's father is flange[0]. Of the IK branches within the joint limits
/// with the point's configuration (Val3ConfigOf), the one nearest the
/// previous move's joints (2π variants included) is taken. Throws
/// Val3Error at the move's file and line, naming the point ("pScan[12]"):
/// a father or a tool's father outside these, a pose out of reach or
/// outside the limits, no branch with its configuration (the
/// configurations that reach it said), a jointRx outside the limits.
std::vector<kinematics::Joints> JointTargets(const kinematics::OpwModel& model,
                                             const Val3ReadApplication& app,
                                             const Val3Path& path);

}  // namespace utcell::programs
