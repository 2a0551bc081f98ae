#include "api/routes.h"

#include "api/cell_calibration_routes.h"
#include "api/cell_routes.h"
#include "api/cscan_routes.h"
#include "api/geometry_routes.h"
#include "api/jobs_routes.h"
#include "api/meta_routes.h"
#include "api/nde_routes.h"
#include "api/parts_routes.h"
#include "api/probe_routes.h"
#include "api/program_import_routes.h"
#include "api/program_routes.h"
#include "api/result_routes.h"
#include "api/scan_routes.h"
#include "api/web_routes.h"
#include "api/weld_inspection.h"
#include "api/weld_routes.h"

namespace utcell::api {

std::unique_ptr<Router> BuildRouter(ApiContext& context) {
  auto router = std::make_unique<Router>();
  RegisterMetaRoutes(*router, context);
  RegisterJobRoutes(*router, context);
  RegisterResultRoutes(*router, context);
  RegisterProgramRoutes(*router, context);
  RegisterProgramImportRoutes(*router, context);
  RegisterScanRoutes(*router, context);
  RegisterNdeRoutes(*router, context);
  RegisterCscanRoutes(*router, context);
  RegisterPartRoutes(*router, context);
  RegisterCellRoutes(*router, context);
  RegisterCellCalibrationRoutes(*router, context);
  RegisterGeometryRoutes(*router, context);
  RegisterProbeRoutes(*router, context);
  RegisterWeldRoutes(*router, context);
  RegisterWeldInspectionRoutes(*router, context);
  RegisterWebRoutes(*router, context);
  return router;
}

}  // namespace utcell::api
