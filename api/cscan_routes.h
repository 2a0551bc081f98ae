#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// The C-scan results of a scan job (seed 000 Fig. 14, 16, 17):
/// GET /api/v1/jobs/{id}/cscan.png, cscan.json, cscan.csv, cscan3d.ply,
/// cscan3d.glb and indications. The imaging stage stores the default
/// renderings; another quantity, palette or dB range is rendered on its first
/// request from the stored grid and stored too, so every later fetch is a
/// stored blob with an ETag (304 on If-None-Match). 404 for an unknown job or
/// one without C-scans, 409 while the job is still running.
void RegisterCscanRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
