#pragma once
// Jobs of mode "pulse_echo_weld": a pulse-echo inspection of a pipe weld with
// an angle-beam probe carried by the RRPR manipulator along seed 001's
// meander (docs/weld-inspection.md). The request is the body of POST
// /api/v1/welds/plan (weld, motion, reparametrization, manipulator,
// singularity_margin_mm) plus "inspection" (wall, material, bead, defects,
// probe, ultrasound settings, levels), or "part_id" of a stored weld part
// (POST /api/v1/parts with wall_mm) instead of the weld and the inspection's
// wall, material, bead and defects; its results are served by GET
// /api/v1/jobs/{id}/weld/{result}.

#include <nlohmann/json.hpp>
#include <string>

#include "api/context.h"
#include "api/router.h"
#include "engine/ultrasound/angle_beam.h"
#include "engine/ultrasound/ascan.h"
#include "engine/welds/planner.h"
#include "engine/welds/weld_echoes.h"
#include "engine/welds/weld_part.h"
#include "engine/welds/weld_scan.h"

namespace utcell::api {

/// A decoded request, every default filled in.
struct WeldInspectionSpec {
  welds::WeldPlanRequest plan;
  welds::WeldPart part;
  ultrasound::AngleBeamProbe probe;
  ultrasound::AscanSettings settings;  // gain: the DAC's + gain_offset_db
  double gain_offset_db = -12.0;
  welds::WeldScanSpec levels;
  welds::EchoOptions echo;
  welds::CalibrationBlock block;
};

/// Reads a request (the job's body). Throws ApiError 422 listing every bad
/// field by JSON pointer (an engine refusal of the part, its defects or the
/// probe named at its pointer under /inspection).
WeldInspectionSpec ParseWeldInspection(const nlohmann::json& body,
                                       std::size_t max_points_limit);

/// The solid the probe sees: the wall material's velocities and density, its
/// attenuation at the probe's frequency.
ultrasound::Solid SolidOf(const welds::WallMaterial& m, double frequency_mhz);

/// The mode's submission: a stored part's members put in place of its
/// part_id, validation, and the estimate (records = sweeps × points per
/// sweep; ascan_bytes their samples, disk_bytes with their stored records,
/// which the server checks against the disk and the quota). The spec stored
/// is the inline request with the part's members written out in full, the
/// same for both forms.
JobMode WeldInspectionJobMode();

/// GET /api/v1/jobs/{id}/weld/{result}: dac.json, top.png, side.png,
/// views.json, indications.json, records.json.
void RegisterWeldInspectionRoutes(Router& router, ApiContext& context);

/// The results the pipeline stores (artifact names "weld_<result>").
inline constexpr const char* kWeldResults[] = {
    "dac.json",   "top.png",          "side.png",
    "views.json", "indications.json", "records.json"};

}  // namespace utcell::api
