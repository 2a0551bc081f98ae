// The job queue over HTTP: submit, list, status, events (SSE), cancel, delete
// and artifacts.
#include "api/jobs_routes.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "api/artifact_response.h"
#include "api/job_events.h"
#include "api/job_json.h"
#include "api/openapi.h"
#include "api/pagination.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "storage/artifact_repository.h"
#include "storage/database.h"
#include "storage/job_repository.h"
#include "storage/scan_file.h"

namespace utcell::api {

namespace {

const nlohmann::json kJobSchema = schema::Object(
    {{"id", schema::String("The job's id")},
     {"mode", schema::String("The job's mode (through_transmission, plan, "
                             "...)")},
     {"part_id", schema::String("The part the job works on")},
     {"state", schema::Enum("Where the job is",
                            {"queued", "planning", "scanning", "imaging",
                             "completed", "failed", "cancelled"})},
     {"progress",
      schema::Object(
          {{"fraction",
            schema::Number("Share of the work done, 0 to 1 (while a scan "
                           "job plans: the share of its planning; "
                           "points_done counts the records)",
                           "", {.min = 0, .max = 1})},
           {"points_done", schema::Integer("Points done", {.min = 0})},
           {"points_total", schema::Integer("Points in all", {.min = 0})}},
          {"fraction", "points_done", "points_total"})},
     {"error", schema::Nullable(schema::Ref("Problem"))},
     {"created_at", schema::String("When the job was queued (ISO 8601, UTC)")},
     {"started_at",
      schema::Nullable(schema::String("When it started (ISO 8601, UTC)"))},
     {"finished_at",
      schema::Nullable(schema::String("When it ended (ISO 8601, UTC)"))},
     {"links",
      {{"type", "object"},
       {"description",
        "Paths of the job's resources: self, events, cancel, and by mode "
        "trajectory, report, cscan_png, ascans"},
       {"additionalProperties", {{"type", "string"}}}}},
     {"request",
      {{"description",
        "GET /api/v1/jobs/{id} only: the spec the job runs with, every "
        "default filled in (PlanJobSpec, ScanJobSpec); a weld plan's or a "
        "diagnostic job's request as it was sent"},
       {"anyOf",
        {schema::Ref("PlanJobSpec"),
         schema::Ref("ScanJobSpec"),
         {{"type", "object"},
          {"description", "A request stored as it was sent"},
          {"additionalProperties", true}}}}}}},
    {"id", "mode", "state", "progress", "error", "created_at", "started_at",
     "finished_at", "links"},
    "A job: its state, progress and error");

const nlohmann::json kEstimateSchema = schema::Object(
    {{"points", schema::Integer("Scan points", {.min = 0})},
     {"lead_points",
      schema::Integer("Points of the lead-ins and lead-outs", {.min = 0})},
     {"lines", schema::Integer("Scan lines", {.min = 0})},
     {"scan_length_mm", schema::Number("Length of the scan lines", "mm")},
     {"path_length_mm", schema::Number("Length of the whole path", "mm")},
     {"cell_time_s", schema::Number("Time the cell takes", "s")},
     {"samples_per_ascan", schema::Integer("Samples of one A-scan")},
     {"ascan_bytes", schema::Integer("Bytes of all A-scans")},
     {"approximate", schema::Boolean("True when the counts are estimated")},
     {"trajectory_bytes",
      schema::Integer("Bytes of trajectory.bin (raster plans and scans)")},
     {"disk_bytes", schema::Integer("Bytes of a scan's records on disk")},
     {"cscan_bytes", schema::Integer("Bytes of a scan's C-scan artifacts")},
     {"memory",
      schema::Object(
          {{"peak_bytes", schema::Integer("Estimated peak memory (bytes)")},
           {"planning_bytes", schema::Integer("Peak of planning (bytes)")},
           {"cell_setup_bytes",
            schema::Integer("Peak of the cell set-up (bytes)")},
           {"scanning_bytes", schema::Integer("Peak of scanning (bytes)")},
           {"imaging_bytes", schema::Integer("Peak of imaging (bytes)")}},
          {}, "A scan's estimated memory by stage")}},
    {}, "What the job will take; the fields depend on the mode");

// The example of POST /api/v1/jobs: a through-transmission scan of a 20 ×
// 10 mm patch of the example part (POST /api/v1/parts) around its disc.
const nlohmann::json kJobExample = {
    {"mode", "through_transmission"},
    {"part_id", "0123456789abcdef"},
    {"scan",
     {{"surface", "x+"},
      {"region_mm", {{"u", {190, 210}}, {"v", {195, 205}}}},
      {"pattern", "zigzag"},
      {"scan_axis", "u"},
      {"step_pitch_mm", 1},
      {"sampling_pitch_mm", 1},
      {"speed_mm_per_s", 50}}},
    {"cell", {{"preset", "dual_staubli"}, {"master_tool", "extension_arm"}}},
    {"ultrasound",
     {{"probe",
       {{"frequency_mhz", 2.25},
        {"element_diameter_mm", 12.7},
        {"bandwidth", 0.6}}},
      {"water_path_mm", "optimal"},
      {"gain_db", 20},
      {"sample_rate_mhz", 50},
      {"record_length_us", 20}}},
    {"emulation", {{"clock", "fast"}, {"seed", 1}}}};

// GET /api/v1/jobs: the state filter, then the page.
std::vector<QueryParam> JobListQuery() {
  std::vector<QueryParam> query = {
      {"state",
       "string",
       "only jobs in this state",
       false,
       "completed",
       {"queued", "planning", "scanning", "imaging", "completed", "failed",
        "cancelled"}}};
  for (QueryParam& param : PageQueryParams()) query.push_back(std::move(param));
  return query;
}

/// A path segment percent-encoded (artifact names such as
/// "cscan.png;quantity=tof;palette=grey;db_range=30").
std::string PercentEncodeSegment(std::string_view in) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (unsigned char c : in) {
    if (std::isalnum(c) || c == '-' || c == '.' || c == '_' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  return out;
}

storage::JobRecord RequireJob(ApiContext& context, const Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::JobRepository jobs(context.database());
  auto job = jobs.Get(id);
  if (!job) throw ApiError::NotFound("no job with id '" + id + "'");
  return *job;
}

/// JobJson of a job, with the progress of the runner's latest snapshot while
/// it runs and the snapshot is of the same state: a stage's own progress (a
/// scan's planning) is published without being written to the database.
nlohmann::json LatestJobJson(ApiContext& context,
                             const storage::JobRecord& job) {
  nlohmann::json json = JobJson(job);
  if (storage::IsTerminal(job.state) || context.events == nullptr) return json;
  if (auto latest = context.events->Latest(job.id, 0);
      latest && latest->snapshot.is_object() &&
      latest->snapshot.value("state", "") == json["state"] &&
      latest->snapshot.contains("progress"))
    json["progress"] = latest->snapshot["progress"];
  return json;
}

/// SSE source: the job's snapshot now, then each newer one the runner
/// publishes, until a terminal state. Event ids are "<epoch>-<seq>"; a
/// Last-Event-ID of this process that is already current suppresses the initial
/// snapshot.
class JobEventStream : public StreamSource {
 public:
  JobEventStream(JobEvents& events, std::string id, nlohmann::json initial,
                 uint64_t seen_seq)
      : events_(events), id_(std::move(id)), seen_(seen_seq) {
    // The runner's latest snapshot is at least as fresh as the database row;
    // without one (e.g. a job finished before a restart) the row is the news,
    // unless the client already has an id from this process.
    if (auto latest = events_.Latest(id_, seen_seq)) {
      seen_ = latest->seq;
      Emit(latest->snapshot, latest->seq);
      terminal_ = IsTerminal(latest->snapshot);
    } else {
      if (seen_seq == 0) Emit(initial, 0);
      terminal_ = IsTerminal(initial);
    }
  }

  State Poll(std::string& out) override {
    EmitLines();
    if (!buffer_.empty()) {
      out += std::move(buffer_);
      buffer_.clear();
      return terminal_ ? State::kEnd : State::kData;
    }
    if (terminal_) return State::kEnd;
    auto event = events_.Latest(id_, seen_);
    if (!event) {
      if (buffer_.empty()) return State::kIdle;
      out += std::move(buffer_);
      buffer_.clear();
      return State::kData;
    }
    seen_ = event->seq;
    Emit(event->snapshot, event->seq);
    terminal_ = IsTerminal(event->snapshot);
    out += std::move(buffer_);
    buffer_.clear();
    return terminal_ ? State::kEnd : State::kData;
  }

 private:
  // One `line` event per scan line completed since the last poll, while the
  // job's scan is live (JobEvents::Live): {"line", "lines_done", "records"}.
  void EmitLines() {
    const std::shared_ptr<LiveScan> live = events_.Live(id_);
    if (!live) return;
    const LiveScan::Status status = live->status();
    for (; lines_sent_ < status.lines_done; ++lines_sent_) {
      const nlohmann::json data = {{"line", lines_sent_},
                                   {"lines_done", lines_sent_ + 1},
                                   {"records", status.records}};
      buffer_ += "event: line\ndata: " + data.dump() + "\n\n";
    }
  }
  static bool IsTerminal(const nlohmann::json& snapshot) {
    auto state = storage::ParseJobState(snapshot.value("state", ""));
    return state && storage::IsTerminal(*state);
  }
  void Emit(const nlohmann::json& snapshot, uint64_t seq) {
    std::string state = snapshot.value("state", "");
    bool state_changed = state != last_state_;
    last_state_ = state;
    buffer_ += "id: " + events_.epoch() + "-" + std::to_string(seq) + "\n";
    buffer_ += state_changed ? "event: state\n" : "event: progress\n";
    buffer_ += "data: " + snapshot.dump() + "\n\n";
  }

  JobEvents& events_;
  std::string id_;
  uint64_t seen_;
  std::string buffer_;
  std::string last_state_;
  bool terminal_ = false;
  std::int64_t lines_sent_ = 0;
};

/// POST /api/v1/jobs
RouteDoc SubmitJobDoc() {
  return {
      .summary = "Queue a job (scan, plan, ...); validated and sized first",
      .tag = "jobs",
      .query = {{"dry_run",
                 "string",
                 "1: validate and estimate only; answers 200 with the "
                 "estimate and queues nothing",
                 false,
                 "0",
                 {"0", "1", "true", "false"}}},
      .request = {{"application/json",
                   schema::Object(
                       {{"mode",
                         schema::Enum("What the job does (diagnostic "
                                      "only with --diagnostics)",
                                      {"through_transmission", "plan",
                                       "pulse_echo_weld", "diagnostic"})},
                        {"part_id",
                         schema::String(
                             "The part to scan or plan; pulse_echo_weld: a "
                             "stored weld part with its wall, instead of "
                             "weld and inspection's wall_mm, material, bead, "
                             "defects")},
                        {"scan", schema::Ref("ScanSpec")},
                        {"cell", schema::Ref("CellSpec")},
                        {"ultrasound", schema::Ref("UltrasoundSpec")},
                        {"emulation", schema::Ref("EmulationSpec")},
                        {"imaging", schema::Ref("ImagingSpec")},
                        {"weld",
                         {{"type", "object"},
                          {"additionalProperties", true},
                          {"description",
                           "pulse_echo_weld: the weld, as POST "
                           "/api/v1/welds/plan takes it (with motion, "
                           "reparametrization, manipulator, "
                           "singularity_margin_mm)"}}},
                        {"motion",
                         {{"type", "object"},
                          {"additionalProperties", true},
                          {"description",
                           "pulse_echo_weld: the meander, as POST "
                           "/api/v1/welds/plan takes it"}}},
                        {"inspection",
                         {{"type", "object"},
                          {"additionalProperties", true},
                          {"description",
                           "pulse_echo_weld: wall_mm, material (steel, "
                           "stainless_steel or an object with both "
                           "velocities), bead, defects (or part_id), probe, "
                           "ultrasound, recording_level_db, grain_db "
                           "(docs/weld-inspection.md)"}}}},
                       {"mode"}, "A job request")}},
      .request_examples = {{"application/json", kJobExample}},
      .responses = {
          {200,
           "dry_run=1: the request is valid; the estimate, and the spec the "
           "job would run with; nothing is stored",
           "application/json",
           schema::Object(
               {{"dry_run", {{"const", true}}},
                {"mode", schema::String("The job's mode")},
                {"estimate", kEstimateSchema},
                {"request",
                 {{"type", "object"},
                  {"description", "The spec with every default filled in"},
                  {"additionalProperties", true}}}},
               {"dry_run", "mode", "estimate"})},
          {202, "Queued; Location names the job", "application/json",
           schema::Object({{"id", schema::String("The job's id")},
                           {"state", {{"const", "queued"}}},
                           {"estimate", kEstimateSchema}},
                          {"id", "state", "estimate"})},
          {422,
           "Invalid, infeasible or over the limits (points, A-scan bytes, "
           "--max-job-memory-bytes), with the estimate",
           "application/problem+json"},
          {503, "The queue is full; see Retry-After",
           "application/problem+json"},
          {507,
           "A scan's estimated records do not fit in the free disk space "
           "or in the database quota (--max-db-bytes); with the estimate",
           "application/problem+json"}}};
}

Response SubmitJob(ApiContext& context, Request& request) {
  nlohmann::json body = ParseJsonBody(request);
  if (!body.is_object()) {
    throw ApiError::Unprocessable("", "the job must be a JSON object");
  }
  Validator v(body);
  auto mode = v.String("/mode");
  if (!mode) v.ThrowIfErrors();
  auto it = context.job_modes.find(*mode);
  if (it == context.job_modes.end()) {
    std::string known;
    for (const auto& [name, unused] : context.job_modes) {
      if (name == "diagnostic" && !context.diagnostics) continue;
      known += (known.empty() ? "" : ", ") + name;
    }
    throw ApiError::Unprocessable(
        "/mode", "mode '" + *mode + "' is not available in this server (" +
                     (known.empty() ? std::string("none") : known) + ")");
  }
  JobAdmission admission = it->second.admit(v, body, context);
  v.ThrowIfErrors();
  const nlohmann::json& estimate = admission.estimate;
  if (auto dry = request.Query("dry_run")) {
    if (*dry != "0" && *dry != "1" && *dry != "true" && *dry != "false")
      throw ApiError::Unprocessable(
          "/query/dry_run",
          "must be 1 or 0 (true or false), got '" + *dry + "'");
    if (*dry == "1" || *dry == "true") {
      // Validated and sized as a real submission; nothing is stored.
      nlohmann::json reply = {
          {"dry_run", true}, {"mode", *mode}, {"estimate", estimate}};
      if (!admission.spec.is_null()) reply["request"] = admission.spec;
      return Response::Json(200, reply);
    }
  }

  storage::JobRepository jobs(context.database());
  if (static_cast<size_t>(jobs.CountQueued()) >=
      context.limits.max_queued_jobs) {
    ApiError full(503, "Service Unavailable",
                  "the job queue is full (" +
                      std::to_string(context.limits.max_queued_jobs) +
                      " queued); retry later");
    full.WithHeader("Retry-After", "5");
    throw full;
  }
  storage::NewJob job;
  job.mode = *mode;
  job.request_json =
      admission.spec.is_null() ? body.dump() : admission.spec.dump();
  if (!admission.part_id.empty()) job.part_id = admission.part_id;
  job.points_total = estimate.value("points", int64_t{0});
  storage::JobRecord record = jobs.Insert(job);
  context.events->Publish(record.id, JobJson(record));
  if (context.wake_workers) context.wake_workers();
  Response r = Response::Json(
      202, {{"id", record.id}, {"state", "queued"}, {"estimate", estimate}});
  r.With("Location", "/api/v1/jobs/" + record.id);
  return r;
}

/// GET /api/v1/jobs
RouteDoc ListJobsDoc() {
  return {.summary = "List jobs, newest first",
          .tag = "jobs",
          .query = JobListQuery(),
          .responses = {{200, "A page of jobs", "application/json",
                         PageSchema(kJobSchema)}}};
}

Response ListJobs(ApiContext& context, Request& request) {
  std::optional<storage::JobState> state;
  if (auto s = request.Query("state")) {
    state = storage::ParseJobState(*s);
    if (!state) {
      throw ApiError::Unprocessable(
          "/query/state", "unknown state '" + *s +
                              "' (queued, planning, scanning, imaging, "
                              "completed, failed, cancelled)");
    }
  }
  const PageQuery query = ParsePageQuery(request);
  storage::JobRepository jobs(context.database());
  auto page = jobs.List(state, query.limit, query.cursor);
  nlohmann::json items = nlohmann::json::array();
  for (const auto& job : page.items)
    items.push_back(LatestJobJson(context, job));
  return Response::Json(200, PageJson(std::move(items), page.next_cursor));
}

/// GET /api/v1/jobs/{id}
RouteDoc GetJobDoc() {
  return {.summary = "A job's state, progress and error",
          .tag = "jobs",
          .responses = {{200, "The job", "application/json", kJobSchema}}};
}

Response GetJob(ApiContext& context, Request& request) {
  const storage::JobRecord job = RequireJob(context, request);
  nlohmann::json json = LatestJobJson(context, job);
  // The spec the job runs with, every default filled in (the
  // request as sent for jobs queued before specs were stored).
  json["request"] = nlohmann::json::parse(job.request_json, nullptr, false);
  if (json["request"].is_discarded()) json["request"] = nullptr;
  return Response::Json(200, json);
}

/// DELETE /api/v1/jobs/{id}
RouteDoc DeleteJobDoc() {
  return {
      .summary = "Delete a finished job and all its data",
      .tag = "jobs",
      .responses = {{204, "Deleted", ""},
                    {409, "The job is still queued or running; cancel it first",
                     "application/problem+json"}}};
}

Response DeleteJob(ApiContext& context, Request& request) {
  auto job = RequireJob(context, request);
  if (!storage::IsTerminal(job.state)) {
    throw ApiError::Conflict("job '" + job.id + "' is " +
                             std::string(storage::ToString(job.state)) +
                             "; cancel it and wait until it ends");
  }
  storage::JobRepository jobs(context.database());
  jobs.Delete(job.id);
  context.database().IncrementalVacuum();
  // The scan file after the row: a crash in between leaves a file no
  // job refers to, which the next start removes (JobRunner::Recover).
  // One that cannot be removed now is left to that too: the job is
  // deleted either way.
  if (const storage::ScanFiles files(context.database().filename());
      files.enabled()) {
    try {
      files.Remove(job.id);
    } catch (const std::filesystem::filesystem_error&) {
    }
  }
  Response r;
  r.status = 204;
  r.content_type = "application/json";
  return r;
}

/// GET /api/v1/jobs/{id}/events
RouteDoc StreamJobEventsDoc() {
  return {.summary =
              "Server-Sent Events: the job's state and progress until it ends",
          .tag = "jobs",
          .responses = {
              {200,
               "text/event-stream; events 'state' and 'progress' carry the job "
               "resource (progress at least every 0.5 s while it runs); "
               "while a scan acquires, 'line' ({line, lines_done, records}) "
               "announces each scan line complete and committed; heartbeat "
               "comments keep the connection open",
               "text/event-stream",
               schema::String("Server-Sent Events (id, event, data lines)")}}};
}

Response StreamJobEvents(ApiContext& context, Request& request) {
  auto job = RequireJob(context, request);
  uint64_t seen = 0;
  std::string_view last = request.Header("Last-Event-ID");
  std::string prefix = context.events->epoch() + "-";
  if (last.starts_with(prefix)) {
    seen = std::strtoull(std::string(last.substr(prefix.size())).c_str(),
                         nullptr, 10);
  }
  Response r;
  r.status = 200;
  r.content_type = "text/event-stream";
  r.body = "retry: 2000\n\n";
  r.stream = std::make_shared<JobEventStream>(*context.events, job.id,
                                              JobJson(job), seen);
  return r;
}

/// POST /api/v1/jobs/{id}/cancel
RouteDoc CancelJobDoc() {
  return {
      .summary =
          "Cancel a queued or running job (it stops at its next checkpoint)",
      .tag = "jobs",
      .no_request_body = true,
      .responses = {
          {202, "Cancelled, or the running job was asked to stop",
           "application/json", kJobSchema},
          {409, "The job has already finished", "application/problem+json"}}};
}

Response CancelJob(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::JobRepository jobs(context.database());
  auto result = jobs.RequestCancel(id);
  if (result == storage::CancelResult::kNotFound) {
    throw ApiError::NotFound("no job with id '" + id + "'");
  }
  auto job = jobs.Get(id);
  if (result == storage::CancelResult::kNotCancellable) {
    throw ApiError::Conflict("job '" + id + "' has already ended (" +
                             std::string(storage::ToString(job->state)) + ")");
  }
  context.events->Publish(id, JobJson(*job));
  if (context.wake_workers) context.wake_workers();
  return Response::Json(202, JobJson(*job));
}

/// GET /api/v1/jobs/{id}/artifacts
RouteDoc ListArtifactsDoc() {
  const nlohmann::json item = schema::Object(
      {{"name", schema::String("The artifact's name (e.g. cscan.json)")},
       {"media_type", schema::String("Its media type")},
       {"bytes", schema::Integer("Its size (bytes)", {.min = 0})},
       {"etag", schema::String("Its strong entity-tag (quotes included)")},
       {"created_at", schema::String("When it was stored (ISO 8601, UTC)")},
       {"link", schema::String("Where to get it")}},
      {"name", "media_type", "bytes", "etag", "link"});
  return {.summary = "Every stored result of a job, by name",
          .tag = "jobs",
          .responses = {
              {200, "The job's artifacts, sorted by name", "application/json",
               schema::Object({{"items", schema::Array(item)}}, {"items"})},
              {404, "No such job", "application/problem+json"}}};
}

Response ListArtifacts(ApiContext& context, Request& request) {
  auto job = RequireJob(context, request);
  storage::ArtifactRepository artifacts(context.database());
  nlohmann::json items = nlohmann::json::array();
  for (const storage::ArtifactInfo& a : artifacts.List(job.id)) {
    items.push_back({{"name", a.name},
                     {"media_type", a.content_type},
                     {"bytes", a.size_bytes},
                     {"etag", a.etag},
                     {"created_at", a.created_at},
                     {"link", "/api/v1/jobs/" + job.id + "/artifacts/" +
                                  PercentEncodeSegment(a.name)}});
  }
  return Response::Json(200, {{"items", items}});
}

/// GET /api/v1/jobs/{id}/artifacts/{name}
RouteDoc GetArtifactDoc() {
  return {
      .summary = "A stored result of a job by name (ETag, If-None-Match)",
      .tag = "jobs",
      .responses = {{200,
                     "The artifact's bytes, in the media type it was stored "
                     "with (e.g. application/json for report.json)",
                     "application/octet-stream",
                     {{"type", "string"}, {"format", "binary"}},
                     {{"application/json",
                       {{"type", "object"},
                        {"additionalProperties", true},
                        {"description", "A JSON artifact (report.json, ...)"}}},
                      {"image/png",
                       {{"type", "string"},
                        {"contentMediaType", "image/png"},
                        {"description", "A PNG artifact (cscan.png, ...)"}}}}},
                    {304, "Not modified", ""},
                    {404,
                     "No such job, or the job has no artifact of that name",
                     "application/problem+json"}},
      .path_examples = {{"name", "trajectory.bin"}}};
}

Response GetArtifact(ApiContext& context, Request& request) {
  auto job = RequireJob(context, request);
  return ArtifactResponse(context, request, job.id,
                          request.path_params.at("name"));
}

}  // namespace

void RegisterJobRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"POST", "/api/v1/jobs", SubmitJobDoc(), SubmitJob},
                {"GET", "/api/v1/jobs", ListJobsDoc(), ListJobs},
                {"GET", "/api/v1/jobs/{id}", GetJobDoc(), GetJob},
                {"DELETE", "/api/v1/jobs/{id}", DeleteJobDoc(), DeleteJob},
                {"GET", "/api/v1/jobs/{id}/events", StreamJobEventsDoc(),
                 StreamJobEvents},
                {"POST", "/api/v1/jobs/{id}/cancel", CancelJobDoc(), CancelJob},
                {"GET", "/api/v1/jobs/{id}/artifacts", ListArtifactsDoc(),
                 ListArtifacts},
                {"GET", "/api/v1/jobs/{id}/artifacts/{name}", GetArtifactDoc(),
                 GetArtifact},
            });
}

}  // namespace utcell::api
