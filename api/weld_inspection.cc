#include "api/weld_inspection.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>

#include "api/artifact_response.h"
#include "api/part_json.h"
#include "api/problem.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "api/weld_part_json.h"
#include "api/weld_routes.h"
#include "engine/core/errors.h"
#include "engine/core/format.h"
#include "engine/welds/trajectory.h"
#include "storage/part_repository.h"
#include "storage/scan_repository.h"

namespace utcell::api {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr std::size_t kMaxScatterers = 400000;

// An engine field ("part.defects[1].d_mm", "probe.frequency_mhz",
// "scan.y_near_mm", "weld.r1_mm", "motion.resolution_mm") as a pointer.
std::string EnginePointer(const std::string& field) {
  // The scan's raster is the motion's meander.
  for (const auto& [scan, motion] :
       {std::pair<std::string_view, std::string_view>{
            "scan.s_step_mm", "/motion/sweep_spacing_mm"},
        {"scan.y_step_mm", "/motion/resolution_mm"},
        {"scan.y_near_mm", "/motion/sweep_offset_mm"},
        {"scan.y_far_mm", "/motion/sweep_length_mm"},
        {"scan", "/motion/sweep_spacing_mm"}}) {
    if (field == scan) return std::string(motion);
  }
  auto strip = [&](std::string_view prefix, std::string_view to) {
    return field.starts_with(prefix)
               ? FieldToPointer(to, field.substr(prefix.size()))
               : std::string();
  };
  for (const auto& [prefix, to] :
       {std::pair<std::string_view, std::string_view>{"part.", "/inspection"},
        {"probe.wedge.angle_deg", ""},
        {"probe.", "/inspection/probe"},
        {"scan.", "/inspection"},
        {"weld.", "/weld"},
        {"motion.", "/motion"}}) {
    if (prefix == "probe.wedge.angle_deg" && field == prefix) {
      return "/inspection/probe/refracted_angle_deg";
    }
    if (std::string p = strip(prefix, to); !p.empty()) return p;
  }
  return "/inspection";
}

void ReadInspection(Validator& v, const nlohmann::json& body,
                    WeldInspectionSpec* spec) {
  if (!v.Object("/inspection")) return;
  v.RejectUnknown("/inspection", {"wall_mm", "material", "bead", "defects",
                                  "probe", "ultrasound", "recording_level_db",
                                  "grain_db", "offset_bin_mm", "depth_bin_mm"});
  welds::WeldPart& part = spec->part;
  part.wall_mm = v.Number("/inspection/wall_mm").value_or(10.0);
  part.material = DecodeWallMaterial(v, "/inspection/material", false)
                      .value_or(*welds::FindWallMaterial("steel"));
  DecodeWeldBead(v, "/inspection/bead", /*with_haz=*/true, &part.bead);
  DecodeWeldDefects(v, "/inspection/defects", &part.defects);
  ultrasound::AngleBeamProbe& p = spec->probe;
  double refracted_deg = 60.0;
  if (v.Object("/inspection/probe", false)) {
    v.RejectUnknown("/inspection/probe",
                    {"frequency_mhz", "element_diameter_mm",
                     "fractional_bandwidth", "refracted_angle_deg", "wedge"});
    auto read = [&](const char* m, double* out) {
      if (auto x = v.Number(std::string("/inspection/probe/") + m, {}, false)) {
        *out = *x;
      }
    };
    read("frequency_mhz", &p.frequency_mhz);
    read("element_diameter_mm", &p.element_diameter_mm);
    read("fractional_bandwidth", &p.fractional_bandwidth);
    read("refracted_angle_deg", &refracted_deg);
    if (v.Object("/inspection/probe/wedge", false)) {
      v.RejectUnknown("/inspection/probe/wedge",
                      {"velocity_m_per_s", "density_kg_per_m3", "height_mm"});
      read("wedge/velocity_m_per_s", &p.wedge.velocity_m_per_s);
      read("wedge/density_kg_per_m3", &p.wedge.density_kg_per_m3);
      read("wedge/height_mm", &p.wedge.height_mm);
    }
  }
  p.mode = refracted_deg == 0.0 ? ultrasound::WaveMode::kLongitudinal
                                : ultrasound::WaveMode::kShear;
  const double c2 = p.mode == ultrasound::WaveMode::kShear
                        ? part.material.shear_m_per_s
                        : part.material.longitudinal_m_per_s;
  try {
    p.wedge.angle_deg =
        ultrasound::IncidenceForRefraction(refracted_deg * kPi / 180.0,
                                           p.wedge.velocity_m_per_s, c2) *
        180.0 / kPi;
  } catch (const InvalidArgument& e) {
    v.Error("/inspection/probe/refracted_angle_deg", e.what());
  }
  ultrasound::AscanSettings& s = spec->settings;
  s.sample_rate_mhz = 50.0;
  s.start_delay_us = 0.0;
  s.record_length_us = 0.0;  // below: from the block and the wall
  s.seed = 1;
  if (v.Object("/inspection/ultrasound", false)) {
    v.RejectUnknown("/inspection/ultrasound",
                    {"sample_rate_mhz", "record_length_us", "noise_rms_counts",
                     "seed", "gain_offset_db"});
    auto read = [&](const char* m, NumberRule rule, double* out) {
      if (auto x = v.Number(std::string("/inspection/ultrasound/") + m, rule,
                            false)) {
        *out = *x;
      }
    };
    read("sample_rate_mhz", {.min = 10, .max = 200}, &s.sample_rate_mhz);
    read("record_length_us", {.min = 1, .max = 500}, &s.record_length_us);
    read("noise_rms_counts", {.min = 0, .max = 100}, &s.noise_rms_counts);
    read("gain_offset_db", {.min = -40, .max = 20}, &spec->gain_offset_db);
    double seed = 1.0;
    read("seed", {.min = 0, .max = 4294967295.0, .integer = true}, &seed);
    s.seed = static_cast<std::uint64_t>(seed);
  }
  auto level = [&](const char* m, NumberRule rule, double* out) {
    if (auto x = v.Number(std::string("/inspection/") + m, rule, false)) {
      *out = *x;
    }
  };
  level("recording_level_db", {.min = -40, .max = 0},
        &spec->levels.recording_level_db);
  level("grain_db", {.min = -80, .max = 0}, &spec->echo.grain_db);
  level("offset_bin_mm", {.min = 0.05, .max = 5}, &spec->levels.offset_bin_mm);
  level("depth_bin_mm", {.min = 0.05, .max = 5}, &spec->levels.depth_bin_mm);
  (void)body;
}

}  // namespace

ultrasound::Solid SolidOf(const welds::WallMaterial& m, double f_mhz) {
  constexpr double kNpPerDb = 0.11512925464970229;
  const double scale =
      std::pow(f_mhz / m.attenuation_ref_mhz, m.attenuation_exponent);
  return {m.longitudinal_m_per_s, m.shear_m_per_s, m.density_kg_per_m3,
          m.longitudinal_db_per_mm * scale * kNpPerDb,
          m.shear_db_per_mm * scale * kNpPerDb};
}

WeldInspectionSpec ParseWeldInspection(const nlohmann::json& body,
                                       std::size_t max_points_limit) {
  if (!body.is_object()) {
    throw ApiError::Unprocessable("", "the request must be a JSON object");
  }
  // The plan's members as POST /api/v1/welds/plan reads them, at the same
  // pointers.
  nlohmann::json plan_body = nlohmann::json::object();
  for (const char* m : {"weld", "motion", "reparametrization", "manipulator",
                        "singularity_margin_mm"}) {
    if (body.contains(m)) plan_body[m] = body[m];
  }
  WeldInspectionSpec spec;
  spec.plan = ParseWeldPlanRequest(plan_body, max_points_limit);
  spec.part.shape = spec.plan.weld;
  Validator v(body);
  v.RejectUnknown("", {"mode", "weld", "motion", "reparametrization",
                       "manipulator", "singularity_margin_mm", "inspection"});
  ReadInspection(v, body, &spec);
  v.ThrowIfErrors();
  // The engine's own checks, at their pointers.
  try {
    const welds::WeldGeometry geometry(spec.part);
    welds::ValidateDefects(geometry);
    const ultrasound::AngleBeam beam(
        spec.probe, SolidOf(spec.part.material, spec.probe.frequency_mhz));
    const double wall = spec.part.wall_mm;
    // The block: 2.4 mm holes at a quarter to 1.75 walls, so that the DAC
    // covers the direct beam and the skip.
    spec.block.thickness_mm = 2.0 * wall + 5.0;
    spec.block.hole_depths_mm = {0.25 * wall, 0.5 * wall, 0.75 * wall,
                                 1.25 * wall, 1.75 * wall};
    if (wall < 10.0) {
      spec.block.thickness_mm = 25.0;
      spec.block.hole_depths_mm = {2.5, 5.0, 7.5, 12.5, 17.5};
    }
    const double cos_t = std::cos(beam.geometry().refracted_rad);
    const double longest =
        std::max(spec.block.hole_depths_mm.back() + 2.0, 2.0 * wall) / cos_t;
    const double needed =
        2.0 * beam.geometry().wedge_delay_us +
        2.0 * (longest + 10.0) / beam.geometry().solid_velocity_mm_per_us;
    if (spec.settings.record_length_us == 0.0) {
      spec.settings.record_length_us = std::ceil(needed);
    } else if (spec.settings.record_length_us < needed) {
      v.Error("/inspection/ultrasound/record_length_us",
              "record_length_us must cover the calibration block's deepest "
              "hole and the full skip: at least " +
                  std::to_string(static_cast<int>(std::ceil(needed))) + " us");
    }
    spec.levels.side = 1;
    spec.levels.y_near_mm = spec.plan.motion.sweep_offset_mm;
    spec.levels.y_far_mm =
        spec.plan.motion.sweep_offset_mm + spec.plan.motion.sweep_length_mm;
    spec.levels.s_step_mm = spec.plan.motion.sweep_spacing_mm;
    spec.levels.y_step_mm = spec.plan.motion.resolution_mm;
    if (spec.plan.motion.type != welds::MotionType::kMeander) {
      v.Error("/motion/type",
              "a weld inspection with an angle-beam probe needs meandering "
              "motion (simple motion rides the weld line, on the cap)");
      v.ThrowIfErrors();
    }
    if (spec.levels.y_near_mm < 0.5 * spec.part.bead.cap_width_mm) {
      v.Error("/motion/sweep_offset_mm",
              "the sweeps must start beyond the cap (half width " +
                  FormatNumber(0.5 * spec.part.bead.cap_width_mm) + " mm)");
    }
    welds::ValidateWeldScan(geometry, spec.levels);
    welds::DiscretizeDefects(geometry, beam.wavelength_mm() / 4.0,
                             kMaxScatterers);
    const ultrasound::AscanSynthesizer synth(
        spec.settings,
        {spec.probe.frequency_mhz, spec.probe.fractional_bandwidth});
  } catch (const InvalidArgument& e) {
    v.Error(EnginePointer(e.field()), e.what());
  } catch (const Infeasible& e) {
    v.Error(EnginePointer(e.field()), e.what());
  }
  v.ThrowIfErrors();
  return spec;
}

namespace {

// The members a stored weld part brings into a job.
constexpr const char* kPartMembers[] = {"wall_mm", "material", "bead",
                                        "defects"};

// A request naming a stored weld part ("part_id") in the inline form: the
// part's shape as "weld", its wall, material, bead (with the HAZ) and defects
// under "inspection". Throws ApiError 422 when the request also gives them
// inline, the part is not a weld part or has no wall, 404 when unknown (as a
// scan job's part_id). Other requests are returned as they are.
nlohmann::json WithStoredPart(const ApiContext& context,
                              const nlohmann::json& request,
                              std::string* part_id) {
  if (!request.is_object() || !request.contains("part_id")) return request;
  Validator v(request);
  const auto id = v.String("/part_id", true, 64);
  if (id && id->empty()) v.Error("/part_id", "must not be empty");
  const std::string both =
      " and part_id both given: the stored weld part brings the weld and the "
      "inspection's wall_mm, material, bead and defects; give them inline or "
      "by part_id, not both";
  if (request.contains("weld")) v.Error("/weld", "weld" + both);
  const nlohmann::json* inspection = v.Find("/inspection", false);
  if (inspection && inspection->is_object()) {
    for (const char* m : kPartMembers) {
      if (inspection->contains(m)) {
        v.Error(std::string("/inspection/") + m,
                std::string("inspection.") + m + both);
      }
    }
  }
  v.ThrowIfErrors();
  storage::PartRepository parts(context.database());
  const auto record = parts.Get(*id, /*with_mesh=*/false);
  if (!record) throw ApiError::NotFound("no part with id '" + *id + "'");
  if (!IsWeldShapeType(record->shape_type)) {
    throw ApiError::Unprocessable(
        "/part_id", "part '" + *id + "' is a " + record->shape_type +
                        ", not a weld part (pipe_circumferential_weld, "
                        "pipe_longitudinal_weld, elbow_weld, branch_weld)");
  }
  const DecodedPart part = PartFromRecord(*record, "/part_id");
  if (!part.weld_part) {
    throw ApiError::Unprocessable(
        "/part_id",
        "part '" + *id + "' is a " + record->shape_type +
            " geometry without its wall: it has no wall_mm (nor a wall "
            "material, bead, haz_mm or defects); store the part with them "
            "(POST /api/v1/parts) or give weld and inspection.wall_mm, "
            "material, bead, defects inline");
  }
  nlohmann::json body = request;
  body.erase("part_id");
  body["weld"] = part.spec.at("shape");
  if (!body.contains("inspection"))
    body["inspection"] = nlohmann::json::object();
  nlohmann::json& out = body["inspection"];
  if (out.is_object()) {
    const welds::WeldPart& w = *part.weld_part;
    out["wall_mm"] = w.wall_mm;
    out["material"] = WallMaterialJson(w.material);
    out["bead"] = WeldBeadJson(w.bead, /*with_haz=*/true);
    out["defects"] = WeldDefectsJson(w.defects);
  }
  *part_id = *id;
  return body;
}

// The spec the job stores and runs with: the request with the part's members
// written out in full (the same for the inline form and a stored part).
nlohmann::json CanonicalRequest(nlohmann::json body,
                                const WeldInspectionSpec& spec) {
  nlohmann::json& inspection = body["inspection"];
  inspection["wall_mm"] = spec.part.wall_mm;
  inspection["material"] = WallMaterialJson(spec.part.material);
  inspection["bead"] = WeldBeadJson(spec.part.bead, /*with_haz=*/true);
  inspection["defects"] = WeldDefectsJson(spec.part.defects);
  return body;
}

// A problem with what a stored part brought in is the part's: /part_id.
FieldError OnPart(const std::string& part_id, FieldError f) {
  if (part_id.empty()) return f;
  bool from_part = f.pointer.starts_with("/weld");
  for (const char* m : kPartMembers) {
    from_part =
        from_part || f.pointer.starts_with(std::string("/inspection/") + m);
  }
  if (from_part) {
    f.message = "the stored part '" + part_id + "' (as " + f.pointer +
                "): " + f.message;
    f.pointer = "/part_id";
  }
  return f;
}

}  // namespace

JobMode WeldInspectionJobMode() {
  JobMode mode;
  mode.resumable = false;
  mode.admit = [](Validator& v, const nlohmann::json& request,
                  const ApiContext& context) {
    JobAdmission admission;
    std::string part_id;
    const nlohmann::json body = WithStoredPart(context, request, &part_id);
    try {
      const WeldInspectionSpec spec =
          ParseWeldInspection(body, context.limits.max_trajectory_points);
      const welds::WeldGeometry geometry(spec.part);
      const welds::WeldTrajectory t = welds::GenerateWeldTrajectory(
          spec.plan.weld, welds::DefaultWeldRange(spec.plan.weld),
          spec.plan.motion, spec.plan.method, spec.plan.max_points);
      const int per_sweep =
          static_cast<int>(std::lround(spec.plan.motion.sweep_length_mm /
                                       spec.plan.motion.resolution_mm)) +
          1;
      const std::int64_t records =
          static_cast<std::int64_t>(t.sweeps.size()) * per_sweep;
      if (records > static_cast<std::int64_t>(welds::kMaxWeldScanAscans)) {
        v.Error("/motion/sweep_spacing_mm",
                "the inspection would make " + std::to_string(records) +
                    " A-scans, more than " +
                    std::to_string(welds::kMaxWeldScanAscans));
      }
      const int samples = static_cast<int>(std::lround(
          spec.settings.record_length_us * spec.settings.sample_rate_mhz));
      // Memory at the peak (imaging): the plan (trajectory and joints, about
      // 400 B a point), the records' poses and joints (64 B) and their JSON
      // (about 160 B), the views' cells (12 B while scanning, 8 B a double
      // and about 10 B of JSON at the end), the scatterer elements.
      const double cells =
          static_cast<double>(t.sweeps.size()) *
          (2.0 * spec.levels.y_far_mm / spec.levels.offset_bin_mm + 2.0 +
           spec.part.wall_mm / spec.levels.depth_bin_mm + 1.0);
      // The A-scans stored (docs/weld-inspection.md "Stored A-scans"): the
      // samples (int16) and the packed record of each, as a scan's
      // disk_bytes counts them; while scanning one chunk of them is held
      // (at most 1024 records and 8 MiB of samples) with its encoding.
      const double ascan_bytes = static_cast<double>(records) * samples * 2.0;
      const double disk_bytes =
          ascan_bytes + static_cast<double>(records) *
                            static_cast<double>(storage::kScanRecordBytes);
      const double chunk =
          std::min(static_cast<double>(std::min<std::int64_t>(records, 1024)) *
                       samples * 2.0,
                   8.0 * 1024 * 1024);
      const double peak = static_cast<double>(t.points.size()) * 400.0 +
                          static_cast<double>(records) * (64.0 + 160.0) +
                          cells * (12.0 + 8.0 + 10.0) + 2.0 * chunk;
      const std::uint64_t limit = context.limits.max_job_memory_bytes;
      if (limit > 0 && peak > static_cast<double>(limit)) {
        v.Error("/motion", "the inspection's estimated peak memory " +
                               FormatNumber(std::round(peak)) +
                               " bytes exceeds --max-job-memory-bytes " +
                               std::to_string(limit) +
                               "; use a coarser motion");
      }
      admission.estimate = {
          {"points", records},
          {"samples_per_ascan", samples},
          {"ascan_bytes", static_cast<std::int64_t>(ascan_bytes)},
          {"disk_bytes", static_cast<std::int64_t>(disk_bytes)},
          {"cell_time_s", t.points.empty() ? 0.0 : t.points.back().time_s},
          {"memory", {{"peak_bytes", static_cast<std::int64_t>(peak)}}}};
      admission.spec = CanonicalRequest(body, spec);
      admission.part_id = part_id;
    } catch (const ApiError& e) {
      for (const FieldError& f : e.errors()) {
        const FieldError g = OnPart(part_id, f);
        v.Error(g.pointer, g.message);
      }
      if (e.errors().empty()) v.Error("", e.what());
    } catch (const InvalidArgument& e) {
      const FieldError g =
          OnPart(part_id, {EnginePointer(e.field()), e.what()});
      v.Error(g.pointer, g.message);
    }
    return admission;
  };
  return mode;
}

namespace {

RouteDoc GetWeldResultDoc() {
  return {
      .summary =
          "A weld inspection's results (mode pulse_echo_weld): "
          "dac.json (the calibration), top.png and side.png (the "
          "views in dB re DAC), views.json (their cells), "
          "indications.json, records.json (pose and joints of "
          "every A-scan)",
      .tag = "results",
      .responses = {{200,
                     "The result: JSON (dac.json, views.json, "
                     "indications.json, records.json) or PNG (top.png, "
                     "side.png)",
                     "application/json",
                     {{"type", "object"}, {"additionalProperties", true}},
                     {{"image/png",
                       {{"type", "string"},
                        {"contentMediaType", "image/png"},
                        {"description", "top.png, side.png"}}}}},
                    {404, "No such job or result", "application/problem+json"},
                    {409, "The job has not finished",
                     "application/problem+json"}},
      .path_examples = {{"result", "indications.json"}}};
}

Response GetWeldResult(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  const std::string& result = request.path_params.at("result");
  if (std::find(std::begin(kWeldResults), std::end(kWeldResults), result) ==
      std::end(kWeldResults)) {
    throw ApiError::NotFound("no weld result '" + result + "'");
  }
  RequireFinishedJob(context, id, "its weld results");
  return ArtifactResponse(context, request, id, "weld_" + result);
}

}  // namespace

void RegisterWeldInspectionRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {{"GET", "/api/v1/jobs/{id}/weld/{result}", GetWeldResultDoc(),
              GetWeldResult}});
}

}  // namespace utcell::api
