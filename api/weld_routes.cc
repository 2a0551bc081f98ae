#include "api/weld_routes.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <exception>
#include <string>
#include <string_view>
#include <vector>

#include "api/openapi.h"
#include "api/problem.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "engine/core/errors.h"
#include "engine/welds/trajectory.h"
#include "engine/welds/weld_shapes.h"

namespace utcell::api {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDegToRad = kPi / 180.0;
constexpr double kRadToDeg = 180.0 / kPi;
constexpr size_t kDefaultMaxPoints = 100000;
// Bounds that keep every quantity physical (and every point-count estimate far
// from overflow): pipes up to 100 m, positions within a kilometre.
constexpr double kMaxLengthMm = 100000.0;
constexpr double kMaxPositionMm = 1000000.0;
constexpr double kMinResolutionMm = 0.001;
constexpr double kMaxAngleDeg = 360.0;

const NumberRule kPositiveLength{.max = kMaxLengthMm, .exclusive_min = 0.0};
const NumberRule kPosition{.min = -kMaxPositionMm, .max = kMaxPositionMm};
const NumberRule kAngle{.min = -kMaxAngleDeg, .max = kMaxAngleDeg};

double Deg(std::optional<double> v, double fallback = 0.0) {
  return v ? *v * kDegToRad : fallback;
}

welds::WeldShape ReadWeld(Validator& v) {
  welds::WeldShape shape = welds::BranchWeld{};
  if (!v.Object("/weld")) return shape;
  auto type = v.Enum("/weld/type", {"branch_weld", "pipe_circumferential_weld",
                                    "pipe_longitudinal_weld", "elbow_weld"});
  if (!type) return shape;
  if (*type == "branch_weld") {
    v.RejectUnknown("/weld", {"type", "r1_mm", "r2_mm", "z0k_mm", "gamma_deg"});
    welds::BranchWeld w;
    w.r1_mm = v.Number("/weld/r1_mm", kPositiveLength).value_or(0.0);
    w.r2_mm = v.Number("/weld/r2_mm", kPositiveLength).value_or(0.0);
    w.z0k_mm = v.Number("/weld/z0k_mm", kPosition).value_or(0.0);
    w.gamma_rad = Deg(v.Number("/weld/gamma_deg", kAngle, false));
    shape = w;
  } else if (*type == "pipe_circumferential_weld") {
    v.RejectUnknown("/weld", {"type", "radius_mm", "z_mm"});
    welds::CircumferentialWeld w;
    w.radius_mm = v.Number("/weld/radius_mm", kPositiveLength).value_or(0.0);
    w.z_mm = v.Number("/weld/z_mm", kPosition).value_or(0.0);
    shape = w;
  } else if (*type == "pipe_longitudinal_weld") {
    v.RejectUnknown("/weld", {"type", "radius_mm", "azimuth_deg", "z_start_mm",
                              "length_mm"});
    welds::LongitudinalWeld w;
    w.radius_mm = v.Number("/weld/radius_mm", kPositiveLength).value_or(0.0);
    w.azimuth_rad = Deg(v.Number("/weld/azimuth_deg", kAngle, false));
    w.z_start_mm = v.Number("/weld/z_start_mm", kPosition).value_or(0.0);
    w.length_mm = v.Number("/weld/length_mm", kPositiveLength).value_or(0.0);
    shape = w;
  } else {
    v.RejectUnknown("/weld", {"type", "radius_mm", "bend_radius_mm", "z_mm",
                              "bend_azimuth_deg"});
    welds::ElbowWeld w;
    w.radius_mm = v.Number("/weld/radius_mm", kPositiveLength).value_or(0.0);
    w.bend_radius_mm =
        v.Number("/weld/bend_radius_mm", kPositiveLength).value_or(0.0);
    w.z_mm = v.Number("/weld/z_mm", kPosition).value_or(0.0);
    w.bend_azimuth_rad = Deg(v.Number("/weld/bend_azimuth_deg", kAngle, false));
    shape = w;
  }
  return shape;
}

welds::MotionSpec ReadMotion(Validator& v) {
  welds::MotionSpec m;
  if (!v.Object("/motion")) return m;
  v.RejectUnknown("/motion", {"type", "sweep_spacing_mm", "sweep_length_mm",
                              "sweep_offset_mm", "resolution_mm",
                              "speed_mm_per_s", "accel_mm_per_s2"});
  auto type = v.Enum("/motion/type", {"simple", "meander"});
  const bool meander = type && *type == "meander";
  m.type = meander ? welds::MotionType::kMeander : welds::MotionType::kSimple;
  m.resolution_mm = v.Number("/motion/resolution_mm",
                             {.min = kMinResolutionMm, .max = kMaxLengthMm})
                        .value_or(1.0);
  m.speed_mm_per_s = v.Number("/motion/speed_mm_per_s",
                              {.max = 1e5, .exclusive_min = 0.0}, false)
                         .value_or(m.speed_mm_per_s);
  m.accel_mm_per_s2 = v.Number("/motion/accel_mm_per_s2",
                               {.max = 1e6, .exclusive_min = 0.0}, false)
                          .value_or(m.accel_mm_per_s2);
  // Sweep fields only mean something for meandering motion; with simple
  // motion they are accepted (a client may toggle the type) and ignored.
  m.sweep_spacing_mm =
      v.Number("/motion/sweep_spacing_mm", kPositiveLength, meander)
          .value_or(0.0);
  m.sweep_length_mm =
      v.Number("/motion/sweep_length_mm", kPositiveLength, meander)
          .value_or(0.0);
  m.sweep_offset_mm =
      v.Number("/motion/sweep_offset_mm",
               {.min = -kMaxLengthMm, .max = kMaxLengthMm}, false)
          .value_or(0.0);
  return m;
}

kinematics::RrprModel ReadManipulator(Validator& v) {
  kinematics::RrprModel model = welds::DefaultRrprModel();
  if (!v.Object("/manipulator", false)) return model;
  v.RejectUnknown("/manipulator", {"a1_mm", "a4_mm", "xk_mm", "yk_mm", "zk_mm",
                                   "phik_deg", "limits"});
  kinematics::RrprDesign& d = model.design;
  const NumberRule length{.min = -kMaxLengthMm, .max = kMaxLengthMm};
  d.a1_mm = v.Number("/manipulator/a1_mm", length, false).value_or(d.a1_mm);
  d.a4_mm = v.Number("/manipulator/a4_mm", length, false).value_or(d.a4_mm);
  d.xk_mm = v.Number("/manipulator/xk_mm", length, false).value_or(d.xk_mm);
  d.yk_mm = v.Number("/manipulator/yk_mm", length, false).value_or(d.yk_mm);
  d.zk_mm = v.Number("/manipulator/zk_mm", length, false).value_or(d.zk_mm);
  if (auto phik = v.Number("/manipulator/phik_deg", kAngle, false)) {
    d.phik_rad = *phik * kDegToRad;
  }
  if (!v.Object("/manipulator/limits", false)) return model;
  v.RejectUnknown("/manipulator/limits",
                  {"theta1_deg", "theta2_deg", "d3_mm", "theta4_deg"});
  struct Joint {
    const char* name;
    int index;
    double scale;  // API unit → engine unit
    double bound;
  };
  for (const Joint& j : {Joint{"theta1_deg", 0, kDegToRad, 7200.0},
                         Joint{"theta2_deg", 1, kDegToRad, 7200.0},
                         Joint{"d3_mm", 2, 1.0, kMaxLengthMm},
                         Joint{"theta4_deg", 3, kDegToRad, 7200.0}}) {
    const std::string p = std::string("/manipulator/limits/") + j.name;
    auto range = v.Vector(p, 2, false);
    if (!range) continue;
    const double lo = (*range)[0], hi = (*range)[1];
    if (!(lo < hi) || std::abs(lo) > j.bound || std::abs(hi) > j.bound) {
      v.Error(p, "must be [lower, upper] with lower < upper, both within ±" +
                     std::to_string(static_cast<int>(j.bound)));
      continue;
    }
    model.lower(j.index) = lo * j.scale;
    model.upper(j.index) = hi * j.scale;
  }
  return model;
}

// The engine names angles in radians; the client sent degrees.
std::string ApiField(std::string field) {
  if (field.ends_with("_rad")) {
    field.replace(field.size() - 4, 4, "_deg");
  }
  return field;
}

nlohmann::json Vec3(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json ErrorReportJson(const welds::ArcLengthErrorReport& r) {
  return {
      {"max_abs_mm", r.max_abs_mm},     {"max_rel_percent", r.max_rel_percent},
      {"variance_mm2", r.variance_mm2}, {"mean_mm", r.mean_mm},
      {"range_mm", r.range_mm},         {"count", r.count}};
}

// The API's arc_length_error: the combined report (PlanWeld's), then each of
// the trajectory's own.
nlohmann::json ArcLengthErrorJson(const welds::WeldTrajectory& trajectory,
                                  const welds::ArcLengthErrorReport& combined) {
  nlohmann::json error = ErrorReportJson(combined);
  error["spacing"] = ErrorReportJson(trajectory.spacing);
  if (trajectory.offset.count > 0) {
    error["offset"] = ErrorReportJson(trajectory.offset);
  }
  if (trajectory.length.count > 0) {
    error["length"] = ErrorReportJson(trajectory.length);
  }
  return error;
}

// PlanWeld's combination, for a trajectory the manipulator could not follow:
// the spacing report with the worst maxima of all three.
welds::ArcLengthErrorReport CombinedReport(const welds::WeldTrajectory& t) {
  welds::ArcLengthErrorReport e = t.spacing;
  for (const welds::ArcLengthErrorReport* r : {&t.offset, &t.length}) {
    if (r->count == 0) continue;
    e.max_abs_mm = std::max(e.max_abs_mm, r->max_abs_mm);
    e.max_rel_percent = std::max(e.max_rel_percent, r->max_rel_percent);
  }
  return e;
}

std::string_view KindName(welds::SegmentKind kind) {
  switch (kind) {
    case welds::SegmentKind::kWeld:
      return "weld";
    case welds::SegmentKind::kSweep:
      return "sweep";
    case welds::SegmentKind::kLink:
      return "link";
  }
  return "weld";
}

std::string_view FailureReason(std::string_view message) {
  if (message.find("unreachable") != std::string_view::npos) {
    return "unreachable";
  }
  if (message.find("joint limits") != std::string_view::npos) {
    return "joint_limits";
  }
  if (message.find("singular") != std::string_view::npos) return "singularity";
  return "infeasible";
}

// Engine failures as problems: fields of the request become pointers; a
// computed point has no place in the request, so it is named by index.
[[noreturn]] void RethrowAsProblem(const welds::WeldPlanRequest& request) {
  try {
    throw;
  } catch (const utcell::Infeasible& e) {
    const std::string& field = e.field();
    if (field.starts_with("points[")) {
      const long index = std::strtol(field.c_str() + 7, nullptr, 10);
      ApiError error = ApiError::Unprocessable("/weld", e.what());
      error.WithMember("point_index", index)
          .WithMember("reason", FailureReason(e.what()));
      // The path itself was fine: its arc-length figures still tell the client
      // how good the re-parametrisation was (the simplified method's sweeps,
      // for one, overshoot any stroke; seed 001 §3.1).
      try {
        const welds::WeldTrajectory t = welds::GenerateWeldTrajectory(
            request.weld,
            request.range ? *request.range
                          : welds::DefaultWeldRange(request.weld),
            request.motion, request.method, request.max_points);
        error.WithMember("arc_length_error",
                         ArcLengthErrorJson(t, CombinedReport(t)));
      } catch (const std::exception&) {
        // Only extra information; the problem stands without it.
      }
      throw error;
    }
    throw ApiError::Unprocessable(FieldToPointer("", ApiField(field)),
                                  e.what());
  } catch (const utcell::InvalidArgument& e) {
    const std::string& field = e.field();
    if (field == "weld.range") {
      throw ApiError::Unprocessable("/weld", e.what());
    }
    ApiError error =
        ApiError::Unprocessable(FieldToPointer("", ApiField(field)), e.what());
    if (field == "motion.resolution_mm") {
      const welds::WeldRange range =
          request.range ? *request.range
                        : welds::DefaultWeldRange(request.weld);
      error.WithMember(
          "estimate", {{"points", welds::EstimatePointCount(request.weld, range,
                                                            request.motion)},
                       {"max_points", request.max_points}});
    }
    throw error;
  }
}

nlohmann::json RequestSchema() {
  return {
      {"type", "object"},
      {"required", {"weld", "motion"}},
      {"additionalProperties", false},
      {"properties",
       {{"weld",
         {{"type", "object"},
          {"required", {"type"}},
          {"description",
           "branch_weld: r1_mm, r2_mm (> r1_mm), z0k_mm, gamma_deg; "
           "pipe_circumferential_weld: radius_mm, z_mm; "
           "pipe_longitudinal_weld: radius_mm, azimuth_deg, z_start_mm, "
           "length_mm; elbow_weld: radius_mm, bend_radius_mm (> radius_mm), "
           "z_mm, bend_azimuth_deg"},
          {"properties",
           {{"type",
             {{"enum",
               {"branch_weld", "pipe_circumferential_weld",
                "pipe_longitudinal_weld", "elbow_weld"}}}},
            {"r1_mm", schema::Number("r1", "mm")},
            {"r2_mm", schema::Number("r2", "mm")},
            {"z0k_mm", schema::Number("z0k", "mm")},
            {"gamma_deg", schema::Number("gamma", "deg")},
            {"radius_mm", schema::Number("radius", "mm")},
            {"z_mm", schema::Number("z", "mm")},
            {"azimuth_deg", schema::Number("azimuth", "deg")},
            {"z_start_mm", schema::Number("z_start", "mm")},
            {"length_mm", schema::Number("length", "mm")},
            {"bend_radius_mm", schema::Number("bend_radius", "mm")},
            {"bend_azimuth_deg", schema::Number("bend_azimuth", "deg")}}}}},
        {"motion",
         {{"type", "object"},
          {"required", {"type", "resolution_mm"}},
          {"additionalProperties", false},
          {"properties",
           {{"type", {{"enum", {"simple", "meander"}}}},
            {"sweep_spacing_mm", schema::Number("sweep_spacing", "mm")},
            {"sweep_length_mm", schema::Number("sweep_length", "mm")},
            {"sweep_offset_mm", schema::Number("sweep_offset", "mm")},
            {"resolution_mm", schema::Number("resolution", "mm")},
            {"speed_mm_per_s", schema::Number("speed", "mm/s")},
            {"accel_mm_per_s2", schema::Number("accel", "mm/s²")}}}}},
        {"reparametrization",
         {{"enum", {"exact", "taylor", "simplified"}}, {"default", "exact"}}},
        {"manipulator",
         {{"type", "object"},
          {"description", "RRPR design; absent members keep the default"},
          {"additionalProperties", false},
          {"properties",
           {{"a1_mm", schema::Number("a1", "mm")},
            {"a4_mm", schema::Number("a4", "mm")},
            {"xk_mm", schema::Number("xk", "mm")},
            {"yk_mm", schema::Number("yk", "mm")},
            {"zk_mm", schema::Number("zk", "mm")},
            {"phik_deg", schema::Number("phik", "deg")},
            {"limits",
             {{"type", "object"},
              {"additionalProperties", false},
              {"properties",
               {{"theta1_deg", schema::Vector(2, "[lower, upper]", "deg")},
                {"theta2_deg", schema::Vector(2, "[lower, upper]", "deg")},
                {"d3_mm", schema::Vector(2, "[lower, upper]", "mm")},
                {"theta4_deg",
                 schema::Vector(2, "[lower, upper]", "deg")}}}}}}}}},
        {"max_points", {{"type", "integer"}, {"minimum", 1}}},
        {"singularity_margin_mm",
         schema::Number("Distance from a singularity the path keeps", "mm",
                        {.min = 0})}}}};
}

nlohmann::json ResponseSchema() {
  using schema::Number;
  const nlohmann::json errors = schema::Object(
      {{"count", schema::Integer("Spacings measured")},
       {"max_abs_mm", Number("Largest deviation from the resolution", "mm")},
       {"max_rel_percent",
        Number("Largest deviation relative to the resolution", "%")},
       {"mean_mm", Number("Mean spacing", "mm")},
       {"range_mm", Number("Largest minus smallest spacing", "mm")},
       {"variance_mm2", Number("Variance of the spacing", "mm²")}});
  nlohmann::json arc = errors;
  arc["properties"]["spacing"] = errors;
  arc["description"] =
      "Arc-length errors of the weld points (spacing: of all points)";
  return schema::Object(
      {{"reparametrization", schema::Enum("The reparametrization used",
                                          {"exact", "taylor", "simplified"})},
       {"point_count", schema::Integer("Points", {.min = 0})},
       {"duration_s", Number("Time of the whole path", "s")},
       {"weld_length_mm", Number("Length of the weld line", "mm")},
       {"points",
        schema::Array(schema::Object(
            {{"index", schema::Integer("Point index", {.min = 0})},
             {"kind", schema::String("weld (on the weld line) or sweep")},
             {"segment", schema::Integer("Segment of the motion")},
             {"time_s", Number("Time", "s")},
             {"phi_deg", Number("Parameter along the weld", "deg")},
             {"position_mm", schema::Vector(3, "Position", "mm")},
             {"normal", schema::Vector(3, "Surface normal (unit)", "")},
             {"velocity_mm_per_s", schema::Vector(3, "Velocity", "mm/s")},
             {"acceleration_mm_per_s2",
              schema::Vector(3, "Acceleration", "mm/s²")}},
            {"index", "position_mm"}))},
       {"joints",
        schema::Array(schema::Object(
            {{"index", schema::Integer("Point index", {.min = 0})},
             {"theta1_deg", Number("Joint 1", "deg")},
             {"theta2_deg", Number("Joint 2", "deg")},
             {"d3_mm", Number("Prismatic joint 3", "mm")},
             {"theta4_deg", Number("Joint 4", "deg")},
             {"singularity_mm", Number("Distance from a singularity", "mm")}},
            {"index", "theta1_deg", "theta2_deg", "d3_mm", "theta4_deg"}))},
       {"sweeps",
        schema::Array(schema::Object(
            {{"index", schema::Integer("Point index", {.min = 0})},
             {"phi_rad",
              Number("Parameter on the weld line (seed 001 Eq. 19)", "rad")},
             {"position_mm", schema::Vector(3, "Position", "mm")}},
            {"index", "phi_rad", "position_mm"}))},
       {"arc_length_error", arc},
       {"singularity",
        schema::Object(
            {{"min_mm", Number("Smallest distance from a singularity", "mm")},
             {"min_index", schema::Integer("Point index of it")},
             {"min_rho_mm", Number("Smallest rho", "mm")},
             {"min_d3_mm", Number("Smallest d3", "mm")},
             {"min_type1_task_mm",
              Number("Smallest type-1 task-space distance", "mm")},
             {"min_type2_task_mm",
              Number("Smallest type-2 task-space distance", "mm")},
             {"margin_mm", Number("The margin asked for", "mm")}})},
       {"manipulator",
        schema::Object(
            {{"a1_mm", Number("a1", "mm")},
             {"a4_mm", Number("a4", "mm")},
             {"xk_mm", Number("xk", "mm")},
             {"yk_mm", Number("yk", "mm")},
             {"zk_mm", Number("zk", "mm")},
             {"phik_deg", Number("phik", "deg")},
             {"limits",
              schema::Object(
                  {{"theta1_deg", schema::Vector(2, "[lower, upper]", "deg")},
                   {"theta2_deg", schema::Vector(2, "[lower, upper]", "deg")},
                   {"d3_mm", schema::Vector(2, "[lower, upper]", "mm")},
                   {"theta4_deg", schema::Vector(2, "[lower, upper]", "deg")}},
                  {}, "Joint limits (deg, d3 in mm)")}},
            {}, "The RRPR design used")}},
      {"points", "joints", "sweeps", "arc_length_error", "singularity"});
}

}  // namespace

welds::WeldPlanRequest ParseWeldPlanRequest(const nlohmann::json& body,
                                            size_t max_points_limit) {
  if (!body.is_object()) {
    throw ApiError::Unprocessable(
        "", "the plan request must be a JSON object, got " +
                std::string(JsonTypeName(body)));
  }
  Validator v(body);
  v.RejectUnknown("", {"weld", "motion", "reparametrization", "manipulator",
                       "max_points", "singularity_margin_mm"});
  welds::WeldPlanRequest request;
  request.weld = ReadWeld(v);
  request.motion = ReadMotion(v);
  if (auto method = v.Enum("/reparametrization",
                           {"exact", "taylor", "simplified"}, false)) {
    request.method = welds::ParseReparametrization(*method);
  }
  request.manipulator = ReadManipulator(v);
  request.max_points = std::min(kDefaultMaxPoints, max_points_limit);
  if (auto n = v.Number("/max_points",
                        {.min = 1,
                         .max = static_cast<double>(max_points_limit),
                         .integer = true},
                        false)) {
    request.max_points = static_cast<size_t>(*n);
  }
  if (auto margin = v.Number("/singularity_margin_mm",
                             {.min = 0.0, .max = kMaxLengthMm}, false)) {
    request.singularity_margin_mm = *margin;
  }
  v.ThrowIfErrors();
  try {
    welds::ValidateWeld(request.weld);
  } catch (...) {
    RethrowAsProblem(request);
  }
  return request;
}

nlohmann::json WeldPlanJson(const welds::WeldPlan& plan,
                            const welds::WeldPlanRequest& request) {
  const std::vector<welds::TrajectoryPoint>& pts = plan.trajectory.points;
  nlohmann::json points = nlohmann::json::array();
  nlohmann::json joints = nlohmann::json::array();
  for (size_t i = 0; i < pts.size(); ++i) {
    const welds::TrajectoryPoint& p = pts[i];
    const welds::WeldPlanPoint& w = plan.plan[i];
    points.push_back(
        {{"index", i},
         {"time_s", p.time_s},
         {"kind", KindName(p.kind)},
         {"segment", p.segment},
         {"position_mm", Vec3(p.position_mm)},
         {"velocity_mm_per_s", Vec3(p.velocity_mm_per_s)},
         {"acceleration_mm_per_s2", Vec3(p.acceleration_mm_per_s2)},
         {"normal", Vec3(p.normal)},
         {"phi_deg", w.x(3) * kRadToDeg}});
    joints.push_back({{"index", i},
                      {"theta1_deg", w.q(0) * kRadToDeg},
                      {"theta2_deg", w.q(1) * kRadToDeg},
                      {"d3_mm", w.q(2)},
                      {"theta4_deg", w.q(3) * kRadToDeg},
                      {"singularity_mm", w.singularity_mm}});
  }
  nlohmann::json sweeps = nlohmann::json::array();
  for (const welds::SweepStartPoint& s : plan.trajectory.sweeps) {
    sweeps.push_back({{"index", s.index},
                      {"phi_rad", s.phi_rad},
                      {"position_mm", Vec3(s.position_mm)}});
  }
  nlohmann::json error =
      ArcLengthErrorJson(plan.trajectory, plan.arc_length_error);
  const welds::SingularitySummary& s = plan.singularity;
  const kinematics::RrprModel& m = request.manipulator;
  nlohmann::json limits;
  limits["theta1_deg"] = {m.lower(0) * kRadToDeg, m.upper(0) * kRadToDeg};
  limits["theta2_deg"] = {m.lower(1) * kRadToDeg, m.upper(1) * kRadToDeg};
  limits["d3_mm"] = {m.lower(2), m.upper(2)};
  limits["theta4_deg"] = {m.lower(3) * kRadToDeg, m.upper(3) * kRadToDeg};
  return {{"reparametrization", welds::ToString(request.method)},
          {"point_count", pts.size()},
          {"duration_s", pts.empty() ? 0.0 : pts.back().time_s},
          {"weld_length_mm", plan.trajectory.weld_length_mm},
          {"points", std::move(points)},
          {"joints", std::move(joints)},
          {"sweeps", std::move(sweeps)},
          {"arc_length_error", std::move(error)},
          {"singularity",
           {{"min_mm", s.min_mm},
            {"min_index", s.min_index},
            {"min_rho_mm", s.min_rho_mm},
            {"min_d3_mm", s.min_d3_mm},
            {"min_type1_task_mm", s.min_type1_task_mm},
            {"min_type2_task_mm", s.min_type2_task_mm},
            {"margin_mm", request.singularity_margin_mm}}},
          {"manipulator",
           {{"a1_mm", m.design.a1_mm},
            {"a4_mm", m.design.a4_mm},
            {"xk_mm", m.design.xk_mm},
            {"yk_mm", m.design.yk_mm},
            {"zk_mm", m.design.zk_mm},
            {"phik_deg", m.design.phik_rad * kRadToDeg},
            {"limits", std::move(limits)}}}};
}

namespace {

/// POST /api/v1/welds/plan
RouteDoc PlanWeldDoc() {
  return {.summary =
              "Plan a pipe-weld inspection path for the RRPR manipulator "
              "(seed 001)",
          .tag = "welds",
          .request = {{"application/json", RequestSchema()}},
          .request_examples = {{"application/json",
                                {{"weld",
                                  {{"type", "pipe_circumferential_weld"},
                                   {"radius_mm", 100},
                                   {"z_mm", 0}}},
                                 {"motion",
                                  {{"type", "simple"},
                                   {"resolution_mm", 20},
                                   {"speed_mm_per_s", 20}}},
                                 {"reparametrization", "exact"}}}},
          .responses = {
              {200,
               "Points, joints per point, sweep starts, arc-length errors and "
               "singularity distances",
               "application/json", ResponseSchema()},
              {400, "Malformed JSON", "application/problem+json"},
              {415, "Not JSON", "application/problem+json"},
              {422,
               "Invalid fields (with pointers), too many points (with the "
               "estimate), or a path the manipulator cannot follow (pointer "
               "/weld with point_index and reason)",
               "application/problem+json"}}};
}

Response PlanWeld(ApiContext& context, Request& request) {
  const nlohmann::json body = ParseJsonBody(request);
  const welds::WeldPlanRequest plan_request =
      ParseWeldPlanRequest(body, context.limits.max_trajectory_points);
  try {
    const welds::WeldPlan plan = welds::PlanWeld(plan_request);
    return Response::Json(200, WeldPlanJson(plan, plan_request));
  } catch (...) {
    RethrowAsProblem(plan_request);
  }
}

}  // namespace

void RegisterWeldRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"POST", "/api/v1/welds/plan", PlanWeldDoc(), PlanWeld},
            });
}

}  // namespace utcell::api
