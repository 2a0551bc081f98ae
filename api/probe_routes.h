#pragma once
// GET /api/v1/probes/beam and /api/v1/probes/beam.png: the sound field of an
// unfocused circular immersion probe (seed 000 §2.3, Fig. 12) — near field,
// last on-axis maximum, optimal water path window and the on-axis pressure
// (exact piston and multi-Gaussian beam), or the x–z picture of |p|.

#include <string>
#include <string_view>

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// Registers GET /api/v1/probes/beam (JSON) and GET /api/v1/probes/beam.png.
/// Bad query values answer 422 naming `/query/<name>`.
void RegisterProbeRoutes(Router& router, ApiContext& context);

/// True when an If-None-Match header value (a list of entity tags, or "*")
/// matches `etag` under the weak comparison RFC 9110 §13.1.2 asks for.
bool IfNoneMatchMatches(std::string_view header, std::string_view etag);

}  // namespace utcell::api
