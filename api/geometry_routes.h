#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// POST /api/v1/trajectories/postprocess, POST /api/v1/calibrations/robots and
/// POST /api/v1/calibrations/workpiece (seed 000 §2.3–§3).
void RegisterGeometryRoutes(Router& router, ApiContext& context);

/// Points accepted by the synchronous post-processing endpoint (its JSON answer
/// is about 200 bytes a point).
inline constexpr size_t kMaxSyncTrajectoryPoints = 500'000;

}  // namespace utcell::api
