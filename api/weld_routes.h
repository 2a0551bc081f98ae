#pragma once
// POST /api/v1/welds/plan: pipe-weld trajectories for the RRPR manipulator of
// seed 001 — weld line and sweeps, the probe pose and joints per point, the
// sweep starts, the arc-length error figures and the singularity distances.

#include <nlohmann/json.hpp>

#include "api/context.h"
#include "api/router.h"
#include "engine/welds/planner.h"

namespace utcell::api {

/// Registers POST /api/v1/welds/plan. Invalid requests answer 422 with JSON
/// pointers into the body; a path the manipulator cannot follow answers 422 on
/// "/weld" with the failing `point_index` and `reason`.
void RegisterWeldRoutes(Router& router, ApiContext& context);

/// Reads and validates a plan request (the body of POST /api/v1/welds/plan):
/// angles in degrees become radians, the manipulator defaults to
/// welds::DefaultRrprModel(). Throws ApiError 422 listing every invalid field;
/// `max_points_limit` is the hard bound on the request's max_points.
welds::WeldPlanRequest ParseWeldPlanRequest(const nlohmann::json& body,
                                            size_t max_points_limit);

/// The response body for a computed plan.
nlohmann::json WeldPlanJson(const welds::WeldPlan& plan,
                            const welds::WeldPlanRequest& request);

}  // namespace utcell::api
