#include "api/geometry_routes.h"

#include <array>

#include "api/openapi.h"
#include "api/pose_json.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "engine/core/errors.h"
#include "engine/geometry/calibration.h"
#include "engine/planning/cam_import.h"
#include "engine/planning/postprocess.h"

namespace utcell::api {

namespace {

const nlohmann::json kVec3 = {{"type", "array"},
                              {"items", {{"type", "number"}}},
                              {"minItems", 3},
                              {"maxItems", 3},
                              {"description", "A point [x, y, z] (mm)"},
                              {"x-unit", "mm"}};

/// A rigid transform as TransformJson writes it.
nlohmann::json TransformSchema(const std::string& description) {
  return schema::Object(
      {{"matrix",
        schema::Array(schema::Vector(4, "A row", ""),
                      "The 4 × 4 homogeneous matrix, row by row (mm)", 4)},
       {"translation_mm", schema::Vector(3, "Translation", "mm")},
       {"euler_xyz_deg", schema::Vector(3, "X-Y-Z Euler angles", "deg")}},
      {"matrix", "translation_mm", "euler_xyz_deg"}, description);
}

/// Engine errors whose field is relative to a request member get it as a
/// prefix.
template <typename F>
auto WithPointerPrefix(const std::string& prefix, F&& f) {
  try {
    return f();
  } catch (const utcell::InvalidArgument& e) {
    throw ApiError::Unprocessable(FieldToPointer(prefix, e.field()), e.what());
  }
}

std::vector<planning::CamPoint> DecodeCamPoints(const Request& request,
                                                size_t max_points,
                                                bool* constraint) {
  std::string media = request.MediaType();
  if (media == "text/csv" || media == "text/plain") {
    if (auto q = request.Query("x_axis_constraint"))
      *constraint = *q != "false";
    try {
      return planning::ParseCamCsv(request.body, max_points);
    } catch (const utcell::InvalidArgument& e) {
      // CSV errors name the line: there is no JSON pointer into a CSV body.
      throw ApiError::Unprocessable("/body",
                                    std::string(e.field()) + ": " + e.what());
    }
  }
  nlohmann::json body = ParseJsonBody(request);
  Validator v(body);
  v.Object("");
  v.RejectUnknown("", {"points", "x_axis_constraint"});
  const nlohmann::json* points = v.Array("/points", true, max_points);
  if (auto c = v.Bool("/x_axis_constraint", false)) *constraint = *c;
  v.ThrowIfErrors();
  std::vector<std::array<double, 6>> raw(points->size());
  for (size_t i = 0; i < points->size(); ++i) {
    const auto& p = (*points)[i];
    if (!p.is_array() || p.size() != 6) {
      v.Error("/points/" + std::to_string(i), "must be [x, y, z, tx, ty, tz]");
      continue;
    }
    for (size_t k = 0; k < 6; ++k) {
      if (!p[k].is_number()) {
        v.Error("/points/" + std::to_string(i) + "/" + std::to_string(k),
                "must be a number");
        break;
      }
      raw[i][k] = p[k].get<double>();
    }
    if (v.errors().size() >= 20) break;
  }
  v.ThrowIfErrors();
  return WithPointerPrefix(
      "", [&] { return planning::CamPointsFromArrays(raw, max_points); });
}

std::vector<Eigen::Vector3d> Points3(Validator& v, const std::string& pointer,
                                     size_t max) {
  std::vector<Eigen::Vector3d> out;
  const nlohmann::json* list = v.Array(pointer, true, max);
  if (!list) return out;
  for (size_t i = 0; i < list->size(); ++i) {
    auto p = v.Vector(pointer + "/" + std::to_string(i), 3);
    if (p) out.emplace_back((*p)[0], (*p)[1], (*p)[2]);
  }
  return out;
}

std::optional<Eigen::Vector3d> Point3(Validator& v,
                                      const std::string& pointer) {
  auto p = v.Vector(pointer, 3);
  if (!p) return std::nullopt;
  return Eigen::Vector3d((*p)[0], (*p)[1], (*p)[2]);
}

/// Engine calibration field names ("origin_mm") map to request members; errors
/// about the point sets as a whole name the master set.
std::string CalibrationPointer(const std::string& field) {
  if (field.empty() || field == "points" || field == "points_M")
    return "/master_points_mm";
  if (field == "points_S") return "/slave_points_mm";
  return FieldToPointer("", field);
}

/// POST /api/v1/trajectories/postprocess
RouteDoc PostprocessTrajectoryDoc() {
  return {
      .summary =
          "Post-process a CAM trajectory with the X-axis constraint (seed 000 "
          "Eq. 10-21)",
      .tag = "engine",
      .query = {{"x_axis_constraint",
                 "string",
                 "for CSV bodies: 'false' lets X follow the motion",
                 false,
                 "true",
                 {"true", "false"}}},
      .request = {{"application/json",
                   {{"type", "object"},
                    {"required", {"points"}},
                    {"properties",
                     {{"points",
                       {{"type", "array"},
                        {"items",
                         {{"type", "array"},
                          {"items", {{"type", "number"}}},
                          {"minItems", 6},
                          {"maxItems", 6}}}}},
                      {"x_axis_constraint", {{"type", "boolean"}}}}}}},
                  {"text/csv",
                   schema::String("One point a line: x, y, z (mm), tx, ty, "
                                  "tz (the tool direction)")}},
      .request_examples =
          {{"application/json",
            {{"points",
              {{0, 0, 0, 1, 0, 0}, {10, 0, 0, 1, 0, 0}, {20, 0, 0, 1, 0, 0}}},
             {"x_axis_constraint", true}}},
           {"text/csv", "0,0,0,1,0,0\n10,0,0,1,0,0\n20,0,0,1,0,0\n"}},
      .responses = {
          {200, "Frames {P_i}: position, X-Y-Z Euler angles and rotation",
           "application/json",
           schema::Object(
               {{"points",
                 schema::Array(schema::Object(
                     {{"position_mm", schema::Vector(3, "Position", "mm")},
                      {"euler_xyz_deg",
                       schema::Vector(3, "X-Y-Z Euler angles", "deg")},
                      {"rotation", schema::Array(schema::Vector(3, "A row", ""),
                                                 "Rotation matrix R_WP", 3)}},
                     {"position_mm", "euler_xyz_deg", "rotation"}))},
                {"summary",
                 schema::Object(
                     {{"count", schema::Integer("Points")},
                      {"x_axis_constraint",
                       schema::Boolean("The constraint applied")},
                      {"reference_direction",
                       schema::Vector(3, "Reference direction in W", "")},
                      {"fallback_count",
                       schema::Integer("Points that fell back")},
                      {"euler_singular_count",
                       schema::Integer("Points at an Euler singularity")}})}},
               {"points", "summary"})},
          {422, "A point is invalid (pointer or CSV line named)",
           "application/problem+json"}}};
}

Response PostprocessTrajectory(ApiContext& context, Request& request) {
  size_t max_points =
      std::min(context.limits.max_trajectory_points, kMaxSyncTrajectoryPoints);
  bool constraint = true;
  auto points = DecodeCamPoints(request, max_points, &constraint);
  planning::PostprocessSummary summary;
  auto frames = planning::PostprocessTrajectory(
      points, {.x_axis_constraint = constraint}, &summary);
  // Written by hand: building a json value per point would cost several
  // times the post-processing itself.
  std::string out;
  out.reserve(frames.size() * 220 + 256);
  out += "{\"points\":[";
  char buf[512];
  for (size_t i = 0; i < frames.size(); ++i) {
    const auto& f = frames[i];
    const auto& R = f.R_WP;
    int n = std::snprintf(
        buf, sizeof buf,
        "%s{\"position_mm\":[%.17g,%.17g,%.17g],\"euler_xyz_deg\":[%.17g,"
        "%.17g,"
        "%.17g],\"rotation\":[[%.17g,%.17g,%.17g],[%.17g,%.17g,%.17g],[%."
        "17g,%.17g,"
        "%.17g]]}",
        i ? "," : "", f.p_WP.x(), f.p_WP.y(), f.p_WP.z(),
        Degrees(f.euler.alpha_rad), Degrees(f.euler.beta_rad),
        Degrees(f.euler.gamma_rad), R(0, 0), R(0, 1), R(0, 2), R(1, 0), R(1, 1),
        R(1, 2), R(2, 0), R(2, 1), R(2, 2));
    out.append(buf, static_cast<size_t>(n));
  }
  const auto& d = summary.reference_direction_W;
  nlohmann::json s = {{"count", frames.size()},
                      {"x_axis_constraint", constraint},
                      {"reference_direction", {d.x(), d.y(), d.z()}},
                      {"fallback_count", summary.fallback_count},
                      {"euler_singular_count", summary.euler_singular_count}};
  out += "],\"summary\":" + s.dump() + "}";
  return Response::Bytes(200, "application/json", std::move(out));
}

/// POST /api/v1/calibrations/robots
RouteDoc CalibrateRobotsDoc() {
  return {
      .summary =
          "Master-slave base calibration X_SM from N >= 3 point pairs "
          "(seed 000 "
          "Eq. 1-3, least squares by default)",
      .tag = "engine",
      .request = {{"application/json",
                   {{"type", "object"},
                    {"required", {"master_points_mm", "slave_points_mm"}},
                    {"properties",
                     {{"master_points_mm",
                       schema::Array(kVec3, "Points measured by the master")},
                      {"slave_points_mm",
                       schema::Array(kVec3, "The same points, by the slave")},
                      {"method",
                       {{"enum", {"least_squares", "exact_4_point"}}}}}}}}},
      .request_examples =
          {{"application/json",
            {{"master_points_mm",
              {{0, 0, 0}, {100, 0, 0}, {0, 100, 0}, {0, 0, 100}}},
             {"slave_points_mm",
              {{1000, 0, 0}, {900, 0, 0}, {1000, -100, 0}, {1000, 0, 100}}},
             {"method", "least_squares"}}}},
      .responses = {
          {200, "X_SM with per-point residuals and RMS", "application/json",
           schema::Object(
               {{"X_SM", TransformSchema("The master's base in the "
                                         "slave's base")},
                {"residuals_mm",
                 schema::Array(schema::Number("A residual", "mm"),
                               "Residual of each point pair")},
                {"rms_mm", schema::Number("RMS residual", "mm")},
                {"max_residual_mm", schema::Number("Largest residual", "mm")},
                {"method", schema::String("The method used")},
                {"relative_thickness",
                 schema::Number("How far the points are from "
                                "coplanar (conditioning)")},
                {"orthonormality_error",
                 schema::Number("Deviation of the fitted rotation "
                                "from orthonormal")}},
               {"X_SM", "residuals_mm", "rms_mm", "method"})},
          {422, "Too few, mismatched or ill-conditioned points",
           "application/problem+json"}}};
}

Response CalibrateRobots(ApiContext&, Request& request) {
  nlohmann::json body = ParseJsonBody(request);
  Validator v(body);
  v.Object("");
  v.RejectUnknown("", {"master_points_mm", "slave_points_mm", "method"});
  auto method = v.Enum("/method", {"least_squares", "exact_4_point"}, false);
  auto m = Points3(v, "/master_points_mm", 1000);
  auto s = Points3(v, "/slave_points_mm", 1000);
  v.ThrowIfErrors();
  if (m.size() != s.size()) {
    throw ApiError::Unprocessable(
        "/slave_points_mm", "has " + std::to_string(s.size()) +
                                " points but "
                                "master_points_mm has " +
                                std::to_string(m.size()) +
                                "; measure the same points with both robots");
  }
  geometry::RobotCalibration cal;
  try {
    cal = geometry::CalibrateRobots(
        m, s,
        method.value_or("least_squares") == "exact_4_point"
            ? geometry::CalibrationMethod::kExact4Point
            : geometry::CalibrationMethod::kLeastSquares);
  } catch (const utcell::InvalidArgument& e) {
    throw ApiError::Unprocessable(CalibrationPointer(e.field()), e.what());
  }
  return Response::Json(200,
                        {{"X_SM", TransformJson(cal.X_SM)},
                         {"residuals_mm", cal.residuals_mm},
                         {"rms_mm", cal.rms_mm},
                         {"max_residual_mm", cal.max_residual_mm},
                         {"method", cal.method},
                         {"relative_thickness", cal.relative_thickness},
                         {"orthonormality_error", cal.orthonormality_error}});
}

/// POST /api/v1/calibrations/workpiece
RouteDoc CalibrateWorkpieceDoc() {
  return {
      .summary =
          "Workpiece frame from three points measured by one robot (seed 000 "
          "Eq. 5-9)",
      .tag = "engine",
      .request = {{"application/json",
                   {{"type", "object"},
                    {"required", {"origin_mm", "x_point_mm", "xy_point_mm"}},
                    {"properties",
                     {{"origin_mm", kVec3},
                      {"x_point_mm", kVec3},
                      {"xy_point_mm", kVec3},
                      {"robot", {{"enum", {"master", "slave"}}}},
                      {"X_SM",
                       schema::Object(
                           {{"matrix",
                             schema::Array(schema::Vector(4, "A row", ""),
                                           "4 × 4 rigid transform (mm)", 4)}},
                           {"matrix"},
                           "The master's base in the slave's base, as "
                           "POST /api/v1/calibrations/robots gives it")}}}}}},
      .request_examples = {{"application/json",
                            {{"origin_mm", {500, 0, 0}},
                             {"x_point_mm", {600, 0, 0}},
                             {"xy_point_mm", {500, 100, 0}},
                             {"robot", "master"}}}},
      .responses = {
          {200, "X_MW (and X_SW when X_SM is given)", "application/json",
           schema::Object({{"X_MW", TransformSchema("The workpiece frame W in "
                                                    "the master's base")},
                           {"X_SW", TransformSchema("W in the slave's base")}},
                          {},
                          "The frame in the measuring robot's base, "
                          "and in the other's with X_SM")},
          {422, "Coincident or collinear points", "application/problem+json"}}};
}

Response CalibrateWorkpiece(ApiContext&, Request& request) {
  nlohmann::json body = ParseJsonBody(request);
  Validator v(body);
  v.Object("");
  v.RejectUnknown("",
                  {"origin_mm", "x_point_mm", "xy_point_mm", "robot", "X_SM"});
  auto o = Point3(v, "/origin_mm");
  auto x = Point3(v, "/x_point_mm");
  auto xy = Point3(v, "/xy_point_mm");
  std::string robot =
      v.Enum("/robot", {"master", "slave"}, false).value_or("master");
  std::optional<Eigen::Isometry3d> X_SM;
  if (v.Object("/X_SM", false)) {
    const nlohmann::json* matrix = v.Array("/X_SM/matrix", true, 4);
    if (matrix && matrix->size() == 4) {
      Eigen::Matrix4d m;
      bool good = true;
      for (int i = 0; i < 4 && good; ++i) {
        auto row = v.Vector("/X_SM/matrix/" + std::to_string(i), 4);
        if (!row) good = false;
        for (int j = 0; good && j < 4; ++j) m(i, j) = (*row)[j];
      }
      if (good) {
        Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
        if ((R.transpose() * R - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
            R.determinant() < 0 || m.row(3) != Eigen::RowVector4d(0, 0, 0, 1)) {
          v.Error("/X_SM/matrix",
                  "must be a rigid transform (orthonormal rotation, det "
                  "+1, last "
                  "row 0 0 0 1)");
        } else {
          Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
          T.linear() = R;
          T.translation() = m.topRightCorner<3, 1>();
          X_SM = T;
        }
      }
    } else if (matrix) {
      v.Error("/X_SM/matrix", "must have 4 rows of 4 numbers");
    }
  }
  v.ThrowIfErrors();
  Eigen::Isometry3d X_BW = WithPointerPrefix(
      "", [&] { return geometry::WorkpieceFrameFromPoints(*o, *x, *xy); });
  nlohmann::json out;
  // The three points are in the measuring robot's base: Eq. 5-7 give that
  // robot's X_BW, and Eq. 8-9 the other's through X_SM.
  if (robot == "master") {
    out["X_MW"] = TransformJson(X_BW);
    if (X_SM)
      out["X_SW"] = TransformJson(geometry::WorkpieceInSlave(*X_SM, X_BW));
  } else {
    out["X_SW"] = TransformJson(X_BW);
    if (X_SM)
      out["X_MW"] = TransformJson(geometry::WorkpieceInMaster(*X_SM, X_BW));
  }
  return Response::Json(200, out);
}

}  // namespace

void RegisterGeometryRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"POST", "/api/v1/trajectories/postprocess",
                 PostprocessTrajectoryDoc(), PostprocessTrajectory},
                {"POST", "/api/v1/calibrations/robots", CalibrateRobotsDoc(),
                 CalibrateRobots},
                {"POST", "/api/v1/calibrations/workpiece",
                 CalibrateWorkpieceDoc(), CalibrateWorkpiece},
            });
}

}  // namespace utcell::api
