#include "api/program_import_routes.h"

#include <cstdio>
#include <span>
#include <string>
#include <vector>

#include "api/openapi.h"
#include "api/pagination.h"
#include "api/program_zip.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "storage/ids.h"
#include "storage/program_repository.h"

namespace utcell::api {
namespace {

using nlohmann::json;

const std::vector<std::string> kZipTypes = {"application/zip",
                                            "application/x-zip-compressed"};

json RobotSchema() {
  return schema::Object(
      {{"application", schema::String("The application's name (its .pjx)")},
       {"files", schema::Array(schema::String("a path in the zip"),
                               "The files of its folder")},
       {"points", schema::Integer("pointRx elements in its data")},
       {"targets",
        schema::Integer("Distinct points its moves reach (movel, movej)")},
       {"moves", schema::Object({{"movel", schema::Integer("movel run")},
                                 {"movej", schema::Integer("movej run")}})},
       {"lines",
        schema::Integer("Waits for an input to rise: the line handshakes of "
                        "the exported programs")},
       {"input_waits", schema::Integer("wait() on an input")},
       {"gated_lines",
        schema::Integer("Lines gated by an output high while it moves (the "
                        "master's dLineStart, the board's line gate)")},
       {"tools",
        {{"type", "object"},
         {"description",
          "Each tool of its data by name: element 0's TCP on "
          "its father"},
         {"additionalProperties",
          schema::Object({{"x_mm", schema::Number("x", "mm")},
                          {"y_mm", schema::Number("y", "mm")},
                          {"z_mm", schema::Number("z", "mm")},
                          {"rx_deg", schema::Number("rx", "deg")},
                          {"ry_deg", schema::Number("ry", "deg")},
                          {"rz_deg", schema::Number("rz", "deg")}})}}}},
      {"application", "files", "points", "targets", "moves", "lines"},
      "One robot's application as read");
}

json ProgramSchema() {
  return schema::Object(
      {{"id", schema::String("The program's id")},
       {"name", schema::String("The name given at upload")},
       {"checksum", schema::String("xxh3:<16 hex> of the zip as uploaded")},
       {"zip_bytes", schema::Integer("The zip's size")},
       {"robots",
        schema::Object({{"master", RobotSchema()}, {"slave", RobotSchema()}},
                       {"master", "slave"})},
       {"agreement",
        schema::Object(
            {{"ok", schema::Boolean("The arms move together point by point: "
                                    "as many moves, the same kinds, the "
                                    "handshakes at the same points")},
             {"point", schema::Integer("Where they first do not: the move's "
                                       "index in the run")},
             {"reason", schema::String("Why, naming both files and lines")}},
            {"ok"}, "Whether the two programs agree")},
       {"created_at", schema::String("When it was uploaded")}},
      {"id", "name", "checksum", "zip_bytes", "robots", "agreement",
       "created_at"},
      "Uploaded VAL3 programs of the two robots");
}

// summary_json: {"robots", "agreement"} as the upload found them.
json ProgramJson(const storage::ProgramRecord& r) {
  const json summary = json::parse(r.summary_json);
  return {{"id", r.id},
          {"name", r.name},
          {"checksum", r.checksum},
          {"zip_bytes", r.zip_bytes},
          {"robots", summary.at("robots")},
          {"agreement", summary.at("agreement")},
          {"created_at", r.created_at}};
}

RouteDoc UploadDoc() {
  std::vector<std::pair<std::string, json>> types;
  std::map<std::string, json> examples;
  for (const auto& t : kZipTypes) {
    types.emplace_back(
        t, json{{"type", "string"},
                {"format", "binary"},
                {"description",
                 "a zip with master/ and slave/, each a VAL3 application "
                 "(.pjx, .pgx, .dtx) in the subset docs/programs.md "
                 "describes, as GET /api/v1/jobs/{id}/programs/val3.zip "
                 "writes it"}});
    examples[t] = "PK…";
  }
  return {
      .summary = "Upload VAL3 programs of the two robots (a zip)",
      .tag = "programs",
      .query = {{"name", "string",
                 "A name for the programs (default: the "
                 "master's application name)",
                 false, "box x+ wall"}},
      .request = types,
      .request_examples = examples,
      .responses = {{201, "Stored; Location names the programs",
                     "application/json", ProgramSchema()},
                    {400, "Empty body", "application/problem+json"},
                    {413,
                     "The body, an entry or the zip's uncompressed total is "
                     "over its limit (member file: the entry)",
                     "application/problem+json"},
                    {415, "Not a zip", "application/problem+json"},
                    {422,
                     "Not a zip, an entry outside master/ and slave/ or with "
                     "'..', or VAL3 outside the subset read: /body, with the "
                     "members file, line and construct",
                     "application/problem+json"}}};
}

Response Upload(ApiContext& context, Request& request) {
  if (request.body.empty())
    throw ApiError::BadRequest("the request body is empty; send the zip");
  const std::string media = request.MediaType();
  bool zip_type = false;
  for (const auto& t : kZipTypes) zip_type = zip_type || media == t;
  if (!zip_type) throw ApiError::UnsupportedMediaType(media, kZipTypes);
  if (request.body.size() > context.limits.max_body_bytes) {
    throw ApiError::PayloadTooLarge(
        "the body has " + std::to_string(request.body.size()) +
        " bytes; at most " + std::to_string(context.limits.max_body_bytes) +
        " are accepted");
  }
  std::optional<std::string> name = request.Query("name");
  if (name && (name->empty() || name->size() > 200))
    throw ApiError::Unprocessable("/query/name", "must have 1 to 200 bytes");
  ProgramZipLimits limits;
  limits.val3.max_array_size = context.limits.max_scan_points;
  const std::map<std::string, std::string> files =
      ExtractProgramZip(request.body, limits);
  const ProgramPair pair = ReadProgramPair(files, limits.val3);
  const json summary = {
      {"robots",
       {{"master", ApplicationSummary(pair.master, files, "master")},
        {"slave", ApplicationSummary(pair.slave, files, "slave")}}},
      {"agreement", PairAgreement(pair)}};
  const auto bytes = std::as_bytes(std::span(request.body));
  char checksum[40];
  std::snprintf(checksum, sizeof checksum, "xxh3:%016llx",
                static_cast<unsigned long long>(storage::ContentHash64(bytes)));
  storage::ProgramRepository programs(context.database());
  const storage::ProgramRecord record = programs.Insert(
      {.name = name.value_or(pair.master.name),
       .checksum = checksum,
       .summary_json = summary.dump(),
       .zip = std::vector<std::byte>(bytes.begin(), bytes.end())});
  Response r = Response::Json(201, ProgramJson(record));
  r.With("Location", "/api/v1/programs/" + record.id);
  return r;
}

RouteDoc ListDoc() {
  return {.summary = "List uploaded programs, newest first",
          .tag = "programs",
          .query = PageQueryParams(),
          .responses = {{200, "A page of programs", "application/json",
                         PageSchema(ProgramSchema())}}};
}

Response List(ApiContext& context, Request& request) {
  const PageQuery query = ParsePageQuery(request);
  storage::ProgramRepository programs(context.database());
  const storage::ProgramPage page = programs.List(query.limit, query.cursor);
  json items = json::array();
  for (const auto& p : page.items) items.push_back(ProgramJson(p));
  return Response::Json(200, PageJson(std::move(items), page.next_cursor));
}

RouteDoc GetDoc() {
  return {.summary = "Uploaded programs: what the reader found per robot",
          .tag = "programs",
          .responses = {
              {200, "The programs", "application/json", ProgramSchema()},
              {404, "No programs with this id", "application/problem+json"}}};
}

Response Get(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::ProgramRepository programs(context.database());
  const auto record = programs.Get(id, /*with_zip=*/false);
  if (!record) throw ApiError::NotFound("no programs with id '" + id + "'");
  return Response::Json(200, ProgramJson(*record));
}

RouteDoc DeleteDoc() {
  return {.summary = "Delete uploaded programs",
          .tag = "programs",
          .responses = {
              {204, "Deleted", ""},
              {404, "No programs with this id", "application/problem+json"},
              {409, "A queued or running job uses them",
               "application/problem+json"}}};
}

Response Delete(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::ProgramRepository programs(context.database());
  switch (programs.Delete(id)) {
    case storage::ProgramDeleteResult::kNotFound:
      throw ApiError::NotFound("no programs with id '" + id + "'");
    case storage::ProgramDeleteResult::kInUse:
      throw ApiError::Conflict("programs '" + id +
                               "' are used by a queued or running job; cancel "
                               "the job or wait until it ends");
    case storage::ProgramDeleteResult::kDeleted:
      break;
  }
  context.database().IncrementalVacuum();
  Response r;
  r.status = 204;
  return r;
}

}  // namespace

void RegisterProgramImportRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"POST", "/api/v1/programs", UploadDoc(), Upload},
                {"GET", "/api/v1/programs", ListDoc(), List},
                {"GET", "/api/v1/programs/{id}", GetDoc(), Get},
                {"DELETE", "/api/v1/programs/{id}", DeleteDoc(), Delete},
            });
}

}  // namespace utcell::api
