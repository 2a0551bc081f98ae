#pragma once

#include "api/context.h"
#include "api/router.h"

namespace utcell::api {

/// Uploaded robot programs (issue 28, the import half): POST
/// /api/v1/programs takes a zip of VAL3 applications in the export's layout
/// (api/program_zip.h), reads them with the VAL3 subset reader and stores
/// the zip; GET /api/v1/programs lists them, GET /api/v1/programs/{id}
/// shows one, DELETE removes one unless a queued or running job uses it.
/// A refused upload stores nothing.
void RegisterProgramImportRoutes(Router& router, ApiContext& context);

}  // namespace utcell::api
