#include "api/scan_routes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>

#include "api/artifact_response.h"
#include "api/openapi.h"
#include "api/problem.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "engine/geometry/euler.h"
#include "storage/acquisition_settings.h"
#include "storage/job_repository.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"

namespace utcell::api {
namespace {

constexpr double kDeg = 57.29577951308232;
/// The mode a weld inspection's stored A-scans name in their settings.
constexpr std::string_view kWeldMode = "pulse_echo_weld";

// Bits of the stored record flags (hw::RecordFlag), by name.
constexpr std::pair<std::uint32_t, const char*> kFlagNames[] = {
    {1u << 0, "missed_trigger"}, {1u << 1, "merged_increments"},
    {1u << 2, "prf_limited"},    {1u << 3, "saturated"},
    {1u << 4, "no_signal"},
};

/// A job's stored scan: where it is stored (its scan file or the main
/// database) and what it holds. A finished job's, or while the job scans (or
/// images) the records committed so far. Throws ApiError 404 (no job, no
/// A-scans) and 409 while the job has not begun storing records.
class StoredScan {
 public:
  StoredScan(ApiContext& context, const std::string& id)
      : job_(RequireJobWithRecords(context, id)),
        source_(context.database(), id),
        scans_(source_.db()) {
    auto info = scans_.Info(id);
    if (!info && !storage::IsTerminal(job_.state))
      throw ApiError::Conflict("job '" + id + "' is " +
                               std::string(storage::ToString(job_.state)) +
                               "; it has stored no A-scan yet");
    if (!info)
      throw ApiError::NotFound("job '" + id + "' (" + job_.mode +
                               ") has no A-scans");
    info_ = std::move(*info);
  }
  const storage::ScanInfo& info() const { return info_; }
  storage::ScanRepository& scans() { return scans_; }
  bool running() const { return !storage::IsTerminal(job_.state); }

 private:
  static storage::JobRecord RequireJobWithRecords(ApiContext& context,
                                                  const std::string& id) {
    storage::JobRepository jobs(context.database());
    auto job = jobs.Get(id);
    if (!job) throw ApiError::NotFound("no job with id '" + id + "'");
    const bool storing = job->state == storage::JobState::kScanning ||
                         job->state == storage::JobState::kImaging;
    if (!storage::IsTerminal(job->state) && !storing)
      throw ApiError::Conflict("job '" + id + "' is " +
                               std::string(storage::ToString(job->state)) +
                               "; its A-scans are not there yet");
    return *job;
  }

  storage::JobRecord job_;
  storage::ScanSource source_;
  storage::ScanRepository scans_;
  storage::ScanInfo info_;
};

Eigen::Isometry3d Pose(const std::array<double, 3>& p,
                       const std::array<double, 4>& q) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).toRotationMatrix();
  X.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return X;
}

nlohmann::json PoseJson(const Eigen::Isometry3d& X) {
  const auto e = geometry::EulerXyzFromRotation(X.linear());
  return {{"position_mm",
           {X.translation().x(), X.translation().y(), X.translation().z()}},
          {"euler_xyz_deg",
           {e.alpha_rad * kDeg, e.beta_rad * kDeg, e.gamma_rad * kDeg}}};
}

/// The A-scan as API.md gives it, with the record's other data added.
/// position_mm is where the beam axis meets the scanned surface: the slave
/// (receiving, outside) probe's axis at its water path, from the poses the
/// encoders gave at the trigger.
nlohmann::json AscanJson(const storage::StoredAscan& a,
                         const storage::ScanInfo& info,
                         const storage::AcquisitionSettings& settings) {
  const storage::ScanRecord& r = a.record;
  const Eigen::Isometry3d X_W_TM = Pose(r.p_W_TM, r.q_W_TM);
  const Eigen::Isometry3d X_W_TS = Pose(r.p_W_TS, r.q_W_TS);
  const double rx_mm = settings.water_path_rx_mm;
  const bool weld = settings.mode == kWeldMode;
  // A weld scan's beam enters the part at its probe's exit point.
  const Eigen::Vector3d p =
      weld ? X_W_TM.translation()
           : Eigen::Vector3d(X_W_TS.translation() +
                             rx_mm * X_W_TS.linear().col(2));
  nlohmann::json flags = nlohmann::json::array();
  for (const auto& [bit, name] : kFlagNames)
    if (r.flags & bit) flags.push_back(name);
  nlohmann::json joints_master = nlohmann::json::array();
  nlohmann::json joints_slave = nlohmann::json::array();
  for (int j = 0; j < 6; ++j) {
    joints_master.push_back(r.joints_master_rad[j] * kDeg);
    joints_slave.push_back(r.joints_slave_rad[j] * kDeg);
  }
  nlohmann::json body = {
      {"index", a.index},
      {"time_s", r.time_s},
      {"position_mm", {p.x(), p.y(), p.z()}},
      {"u_mm", r.u_mm},
      {"v_mm", r.v_mm},
      {"line", r.line},
      {"start_us", settings.start_us},
      {"sample_rate_mhz", settings.sample_rate_mhz},
      {"gain_db", settings.gain_db},
      {"unit", "counts"},
      {"full_scale_counts", settings.full_scale_counts},
      {"flags", flags},
      {"saturated_samples", r.saturated_samples},
      {"min_count", r.min_count},
      {"max_count", r.max_count},
      {"X_W_master_tool", PoseJson(X_W_TM)},
      {"X_W_slave_tool", PoseJson(X_W_TS)},
      {"joints_deg", {{"master", joints_master}, {"slave", joints_slave}}},
      {"positioner_deg", r.positioner_rad * kDeg},
      {"records", info.records_stored},
      {"samples", a.samples}};
  if (weld) {
    // The record layout of docs/weld-inspection.md "Stored A-scans".
    body["weld"] = {{"s_mm", r.u_mm},
                    {"y_mm", r.v_mm},
                    {"sweep", r.line},
                    {"X_W_probe", PoseJson(X_W_TM)},
                    {"joints",
                     {{"q1_deg", r.joints_master_rad[0] * kDeg},
                      {"q2_deg", r.joints_master_rad[1] * kDeg},
                      {"d3_mm", r.joints_master_rad[2]},
                      {"q4_deg", r.joints_master_rad[3] * kDeg}}}};
  }
  return body;
}

/// A number as a person writes it ("0.5", "9999"), for messages.
std::string Short(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", x);
  return text;
}

/// How far (mm, in the surface's (u, v) plane) a query may lie from the
/// nearest record and still be answered: one pitch of the scan, the larger of
/// its step pitch and its sampling pitch, as stored in its acquisition
/// settings. 0 when the settings give neither: nothing to judge "too far" by,
/// so every query is answered.
double AnswerRadiusMm(const storage::AcquisitionSettings& settings) {
  return std::max(settings.step_pitch_mm, settings.sampling_pitch_mm);
}

Response JsonResponse(std::string body) {
  return Response::Bytes(200, "application/json", std::move(body));
}

nlohmann::json AscanSchema() {
  using schema::Number;
  const nlohmann::json joints = schema::Vector(6, "Joint angles J1..J6", "deg");
  return schema::Object(
      {{"index", schema::Integer("Record index", {.min = 0})},
       {"time_s", Number("Time of the trigger since the scan started", "s")},
       {"position_mm",
        schema::Vector(3, "Where the beam axis meets the surface, in W", "mm")},
       {"u_mm", Number("Surface coordinate u", "mm")},
       {"v_mm", Number("Surface coordinate v", "mm")},
       {"line", schema::Integer("Scan line", {.min = 0})},
       {"start_us", Number("Time of the first sample", "µs")},
       {"sample_rate_mhz", Number("Sample rate", "MHz")},
       {"gain_db", Number("Receiver gain", "dB")},
       {"unit", schema::Enum("Unit of the samples", {"counts"})},
       {"full_scale_counts", schema::Integer("Counts at full scale")},
       {"flags",
        schema::Array(schema::Enum("A flag of the record",
                                   {"missed_trigger", "merged_increments",
                                    "prf_limited", "saturated", "no_signal"}),
                      "What the board flagged on this record")},
       {"saturated_samples", schema::Integer("Samples at full scale")},
       {"min_count", schema::Integer("Smallest sample")},
       {"max_count", schema::Integer("Largest sample")},
       {"X_W_master_tool", schema::Pose("The master's tool at the trigger")},
       {"X_W_slave_tool", schema::Pose("The slave's tool at the trigger")},
       {"joints_deg", schema::Object({{"master", joints}, {"slave", joints}},
                                     {"master", "slave"})},
       {"positioner_deg", Number("Positioner angle", "deg")},
       {"records", schema::Integer("Records the job stored")},
       {"weld",
        schema::Object(
            {{"s_mm", Number("Arc length along the weld (= u_mm)", "mm")},
             {"y_mm", Number("The probe's offset from the weld centre line "
                             "(= v_mm)",
                             "mm")},
             {"sweep", schema::Integer("The meander's sweep", {.min = 0})},
             {"X_W_probe",
              schema::Pose("The probe at its exit point: x across the weld "
                           "towards the beam, z the outward normal")},
             {"joints",
              schema::Object({{"q1_deg", Number("RRPR joint q1", "deg")},
                              {"q2_deg", Number("RRPR joint q2", "deg")},
                              {"d3_mm", Number("RRPR joint d3", "mm")},
                              {"q4_deg", Number("RRPR joint q4", "deg")}},
                             {"q1_deg", "q2_deg", "d3_mm", "q4_deg"})}},
            {"s_mm", "y_mm", "sweep", "X_W_probe", "joints"})},
       {"samples",
        schema::Array(schema::Integer("A sample (counts)"), "The A-scan")}},
      {"index", "time_s", "position_mm", "u_mm", "v_mm", "start_us",
       "sample_rate_mhz", "samples"});
}

RouteDoc::Reply AscanOk() {
  return {200,
          "The A-scan (int16 counts) with its time stamp, position and poses",
          "application/json", AscanSchema()};
}

/// AscanOk with distance_mm: how far the record lies from the (u, v) asked.
RouteDoc::Reply NearestAscanOk() {
  RouteDoc::Reply reply = AscanOk();
  reply.description =
      "The stored A-scan nearest to (u_mm, v_mm), as by index, with "
      "distance_mm: its distance from (u_mm, v_mm) in the surface's (u, v) "
      "plane (mm)";
  reply.schema["properties"]["distance_mm"] =
      schema::Number("Distance of the record from (u_mm, v_mm) on the surface",
                     "mm", {.min = 0});
  reply.schema["required"].push_back("distance_mm");
  return reply;
}

/// GET /api/v1/jobs/{id}/ascans/{index}
RouteDoc GetAscanDoc() {
  return {.summary = "One stored A-scan by its record index",
          .tag = "results",
          .responses = {
              AscanOk(),
              {404, "No such job or record", "application/problem+json"},
              {409,
               "The job has not stored A-scans yet, or not this record yet "
               "(while it scans, the records committed so far are served)",
               "application/problem+json"}}};
}

Response GetAscan(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  const std::string& text = request.path_params.at("index");
  std::int64_t index = -1;
  const auto [end, ec] =
      std::from_chars(text.data(), text.data() + text.size(), index);
  if (ec != std::errc() || end != text.data() + text.size() || index < 0)
    throw ApiError::Unprocessable(
        "/path/index",
        "must be a record index (a non-negative integer), got '" + text + "'");
  StoredScan scan(context, id);
  const storage::ScanInfo& info = scan.info();
  auto a = scan.scans().Get(id, index);
  if (!a && scan.running())
    throw ApiError::Conflict("job '" + id + "' has committed " +
                             std::to_string(info.records_stored) +
                             " records so far; record " + text +
                             " is not there yet");
  if (!a)
    throw ApiError::NotFound(
        "job '" + id + "' has " + std::to_string(info.records_stored) +
        " records (0 to " + std::to_string(info.records_stored - 1) +
        "); there is no record " + text);
  return JsonResponse(
      AscanJson(*a, info,
                storage::DecodeAcquisitionSettings(info.settings_json))
          .dump());
}

/// GET /api/v1/jobs/{id}/ascans
RouteDoc FindAscanDoc() {
  return {
      .summary = "The stored A-scan nearest to a surface position (u, v)",
      .tag = "results",
      .query = {{"u_mm", "number", "surface coordinate u (mm)", true, 200},
                {"v_mm", "number", "surface coordinate v (mm)", true, 200}},
      .responses = {NearestAscanOk(),
                    {404,
                     "No such job, no record stored, or none within one "
                     "pitch (the larger of the step and sampling pitch) of "
                     "(u_mm, v_mm); names the query and the nearest record",
                     "application/problem+json"},
                    {409,
                     "The job has not stored A-scans yet (while it scans, the "
                     "nearest of the records committed so far is served)",
                     "application/problem+json"},
                    {422, "u_mm or v_mm missing or not a number",
                     "application/problem+json"}}};
}

Response FindAscan(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  auto u = QueryNumber(request, "u_mm");
  auto v = QueryNumber(request, "v_mm");
  if (!u) throw ApiError::Unprocessable("/query/u_mm", "is required");
  if (!v) throw ApiError::Unprocessable("/query/v_mm", "is required");
  StoredScan scan(context, id);
  const storage::ScanInfo& info = scan.info();
  auto a = scan.scans().Nearest(id, *u, *v);
  if (!a && scan.running())
    throw ApiError::Conflict("job '" + id + "' has committed no record yet");
  if (!a) throw ApiError::NotFound("job '" + id + "' stored no record");
  const storage::AcquisitionSettings settings =
      storage::DecodeAcquisitionSettings(info.settings_json);
  const double distance = std::hypot(a->record.u_mm - *u, a->record.v_mm - *v);
  const double radius = AnswerRadiusMm(settings);
  if (radius > 0 && distance > radius) {
    // Off the scanned area: the edge record would be an A-scan of
    // somewhere else.
    throw ApiError::NotFound(
        "job '" + id + "' has no record within one pitch (" + Short(radius) +
        " mm) of (u_mm, v_mm) = (" + Short(*u) + ", " + Short(*v) +
        "): the nearest, record " + std::to_string(a->index) + " at (" +
        Short(a->record.u_mm) + ", " + Short(a->record.v_mm) + "), is " +
        Short(distance) + " mm away")
        .WithMember("u_mm", *u)
        .WithMember("v_mm", *v)
        .WithMember("pitch_mm", radius)
        .WithMember("nearest", {{"index", a->index},
                                {"u_mm", a->record.u_mm},
                                {"v_mm", a->record.v_mm},
                                {"distance_mm", distance}});
  }
  nlohmann::json body = AscanJson(*a, info, settings);
  body["distance_mm"] = distance;
  return JsonResponse(body.dump());
}

}  // namespace

void RegisterScanRoutes(Router& router, ApiContext& context) {
  AddRoutes(
      router, context,
      {
          {"GET", "/api/v1/jobs/{id}/ascans/{index}", GetAscanDoc(), GetAscan},
          {"GET", "/api/v1/jobs/{id}/ascans", FindAscanDoc(), FindAscan},
      });
}

}  // namespace utcell::api
