#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// GET /api/v1/jobs/{id}/export.nde: a completed scan job's A-scans and
/// C-scans as an NDE open format file (api/nde_export.h), written into a
/// temporary file beside the database and streamed from it
/// (docs/nde-export.md). 404 for an unknown job or one without C-scans, 409
/// while it runs, 422 for a job that is not a scan of a kind the export knows,
/// 507 when the disk has no room for it (checked before, or found full while
/// writing: the temporary file is removed and nothing partial is sent).
void RegisterNdeRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
