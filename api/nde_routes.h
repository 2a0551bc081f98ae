#pragma once

#include <string>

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

/// Removes the temporary export files a server on the database at
/// `database_path` left when it died mid-export ("<name>.export-*.nde"
/// beside it); for the server's start, before it serves. Returns how many;
/// never throws (a file that cannot be removed stays).
int RemoveStaleNdeExports(const std::string& database_path);

}  // namespace utcell::api
