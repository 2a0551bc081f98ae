#include "api/nde_routes.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <memory>
#include <numbers>
#include <span>
#include <string>
#include <system_error>
#include <vector>

#include "api/cscan_json.h"
#include "api/nde_export.h"
#include "api/problem.h"
#include "api/route_table.h"
#include "storage/acquisition_settings.h"
#include "storage/artifact_repository.h"
#include "storage/clock.h"
#include "storage/database.h"
#include "storage/job_repository.h"
#include "storage/part_repository.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"

namespace utcell::api {
namespace {

/// Streams a file already unlinked (it goes with its descriptor) a MiB a
/// poll.
class UnlinkedFileStream final : public StreamSource {
 public:
  explicit UnlinkedFileStream(int fd) : fd_(fd) {}
  ~UnlinkedFileStream() override { ::close(fd_); }
  UnlinkedFileStream(const UnlinkedFileStream&) = delete;
  UnlinkedFileStream& operator=(const UnlinkedFileStream&) = delete;
  State Poll(std::string& out) override {
    const std::size_t start = out.size();
    out.resize(start + (std::size_t{1} << 20));
    std::size_t got = 0;
    while (start + got < out.size()) {
      const ssize_t n =
          ::read(fd_, out.data() + start + got, out.size() - start - got);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {
        out.resize(start + got);
        return State::kEnd;
      }
      got += static_cast<std::size_t>(n);
    }
    return State::kData;
  }

 private:
  int fd_;
};

/// A temporary file's name, removed at destruction unless released.
class TempPath {
 public:
  explicit TempPath(std::filesystem::path path) : path_(std::move(path)) {}
  ~TempPath() {
    if (!path_.empty()) {
      std::error_code ec;
      std::filesystem::remove(path_, ec);
    }
  }
  TempPath(const TempPath&) = delete;
  TempPath& operator=(const TempPath&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Where the export's temporary file goes: beside the database (the disk
/// that holds the scan), or the system's temporary directory for an
/// in-memory database.
std::filesystem::path ExportDirectory(storage::Database& db) {
  if (db.is_memory()) return std::filesystem::temp_directory_path();
  const std::filesystem::path dir =
      std::filesystem::path(db.filename()).parent_path();
  return dir.empty() ? std::filesystem::current_path() : dir;
}

/// The temporary files' names begin with the database's own name
/// ("utcell.db.export-"), so a server removes its own leftovers only.
std::string ExportPrefix(const std::string& database_path) {
  const std::string name =
      std::filesystem::path(database_path).filename().string();
  return (name.empty() ? std::string("memory") : name) + ".export-";
}

/// A new empty file in `dir` with a unique name (mkstemps), closed.
std::filesystem::path MakeTempFile(const std::filesystem::path& dir,
                                   const std::string& prefix,
                                   const std::string& job_id) {
  std::string name = (dir / (prefix + job_id + "-XXXXXX.nde")).string();
  const int fd = ::mkstemps(name.data(), 4);
  if (fd < 0) {
    const int e = errno;
    if (e == ENOSPC || e == EDQUOT)
      throw ApiError(
          507, std::string(StatusTitle(507)),
          "no room for the export's temporary file in " + dir.string())
          .WithMember("reason", "disk_full");
    throw std::system_error(e, std::generic_category(),
                            "creating a temporary file in " + dir.string());
  }
  ::close(fd);
  return name;
}

nlohmann::json StoredJson(storage::ArtifactRepository& artifacts,
                          const std::string& id, const char* name) {
  auto a = artifacts.Get(id, name);
  if (!a) throw ApiError::NotFound("job '" + id + "' has no " + name);
  return nlohmann::json::parse(std::string_view(
      reinterpret_cast<const char*>(a->data.data()), a->data.size()));
}

/// The job, finished, of a kind the export knows.
storage::JobRecord RequireExportableJob(ApiContext& context,
                                        const std::string& id) {
  storage::JobRepository jobs(context.database());
  auto job = jobs.Get(id);
  if (!job) throw ApiError::NotFound("no job with id '" + id + "'");
  if (!NdeExportable(job->mode))
    throw ApiError::Unprocessable(
        "/id", "job '" + id + "' is a " + job->mode +
                   " job; the NDE export takes a through-transmission scan "
                   "job or a pulse-echo weld inspection");
  if (!storage::IsTerminal(job->state))
    throw ApiError::Conflict("job '" + id + "' is " +
                             std::string(storage::ToString(job->state)) +
                             "; its export is served once it has completed");
  return *job;
}

constexpr std::string_view kWeldMode = "pulse_echo_weld";

/// What a weld inspection's file holds besides its A-scans: the grid is the
/// raster its records lie on (u = s, v = y, the stored settings' "weld"
/// raster; a sweep, constant s, is a column), the specimen the pipe the probe
/// rides on, and gate A the whole record: each node's C-scan is its record's
/// largest |count| (% of full scale) and that sample's time (a weld job keeps
/// no cscan.json; its own gate maps samples into the views). One pass over
/// the records' samples, O(grid).
NdeScanDescription WeldContent(const storage::JobRecord& job,
                               const storage::ScanInfo& info,
                               storage::ScanRepository& scans,
                               NdeContent& content) {
  const nlohmann::json stored = nlohmann::json::parse(info.settings_json);
  const storage::AcquisitionSettings settings =
      storage::DecodeAcquisitionSettings(info.settings_json);
  const nlohmann::json weld = stored.value("weld", nlohmann::json::object());
  const nlohmann::json raster = weld.value("raster", nlohmann::json::object());
  auto count = [](double begin, double end, double step) {
    return static_cast<int>(std::floor(std::abs(end - begin) / step + 1e-9)) +
           1;
  };
  NdeGrid& g = content.grid;
  g.u0_mm = raster.value("s_begin_mm", 0.0);
  g.pitch_u_mm = raster.value("s_step_mm", 1.0);
  g.width = count(g.u0_mm, raster.value("s_end_mm", 0.0), g.pitch_u_mm);
  g.v0_mm = raster.value("y_near_mm", 0.0);
  g.pitch_v_mm = raster.value("y_step_mm", 1.0);
  g.height = count(g.v0_mm, raster.value("y_far_mm", 0.0), g.pitch_v_mm);
  g.lines_along_u = false;
  content.full_scale_counts = settings.full_scale_counts;

  NdeGateCscans gate{.name = "Gate A"};
  const std::size_t nodes = static_cast<std::size_t>(g.width) * g.height;
  gate.peak_percent.assign(nodes, std::numeric_limits<double>::quiet_NaN());
  gate.time_s.assign(nodes, std::numeric_limits<double>::quiet_NaN());
  std::vector<double> best(nodes, -1.0);  // the node's record's distance
  const std::size_t n = static_cast<std::size_t>(info.samples_per_record);
  const double fs = settings.full_scale_counts;
  scans.ForEachChunk(job.id, [&](const storage::ScanChunkView& chunk) {
    for (std::size_t i = 0; i < chunk.records.size(); ++i) {
      const storage::ScanRecord& r = chunk.records[i];
      const auto node = NdeNodeOf(g, r.u_mm, r.v_mm);
      if (!node) continue;
      const auto [c, row] = *node;
      const std::size_t k = static_cast<std::size_t>(row) * g.width + c;
      const double d = std::hypot(r.u_mm - (g.u0_mm + c * g.pitch_u_mm),
                                  r.v_mm - (g.v0_mm + row * g.pitch_v_mm));
      // The node's A-scan is its nearest record's (ties: the lower index).
      if (best[k] >= 0 && d >= best[k]) continue;
      best[k] = d;
      const std::span<const std::int16_t> a = chunk.samples.subspan(i * n, n);
      std::size_t at = 0;
      int peak = -1;
      for (std::size_t j = 0; j < a.size(); ++j) {
        if (std::abs(int{a[j]}) > peak) peak = std::abs(int{a[j]}), at = j;
      }
      gate.peak_percent[k] = 100.0 * peak / fs;
      gate.time_s[k] = (settings.start_us +
                        static_cast<double>(at) / settings.sample_rate_mhz) *
                       1e-6;
    }
  });
  content.gates.push_back(std::move(gate));

  // The wall the probe rides on: the pipe of a circumferential or
  // longitudinal weld (an elbow weld's: its straight pipe's diameter, the
  // torus' tube's too), the main pipe (r2) of a branch weld.
  const nlohmann::json spec = nlohmann::json::parse(job.request_json);
  const nlohmann::json line = spec.value("weld", nlohmann::json::object());
  const std::string type = line.value("type", "");
  const double radius_mm = type == "branch_weld" ? line.value("r2_mm", 0.0)
                                                 : line.value("radius_mm", 0.0);
  nlohmann::json shape = {
      {"type", "tube"},
      {"outer_diameter_mm", 2.0 * radius_mm},
      {"u_orientation", type == "pipe_longitudinal_weld" ? "Along" : "Around"}};
  return {
      .settings = settings,
      .shape = shape,
      .surface = "outer",
      .grid = g,
      .gate_start_us = settings.start_us,
      .gate_length_us = settings.samples_per_record / settings.sample_rate_mhz,
      .gate_threshold_percent_fsh = 0.0,
      .trigger_rate_hz = 0.0,
      .weld = weld};
}

/// Writes `content` and the stored scan of `id` into a temporary file beside
/// the database (507 when the disk has no room, before or while writing) and
/// serves it from its descriptor, the name unlinked.
Response WriteAndServe(storage::Database& db, const NdeContent& content,
                       const storage::ScanInfo& info,
                       storage::ScanRepository& scans, const std::string& id) {
  // The disk check: the file's bound (uncompressed) against the free space.
  const std::filesystem::path dir = ExportDirectory(db);
  const std::uint64_t bound = NdeFileBoundBytes(content, info);
  const std::uint64_t available = std::filesystem::space(dir).available;
  if (bound > available) {
    throw ApiError(507, std::string(StatusTitle(507)),
                   "the export needs up to " + std::to_string(bound) +
                       " bytes in " + dir.string() + ", which has " +
                       std::to_string(available) + " free")
        .WithMember("estimate_bytes", bound)
        .WithMember("available_bytes", available);
  }

  TempPath temp(
      MakeTempFile(dir, ExportPrefix(db.is_memory() ? "" : db.filename()), id));
  try {
    WriteNdeFile(temp.path(), content, scans, id);
  } catch (const NdeWriteError& e) {
    if (e.disk_full()) {
      throw ApiError(507, std::string(StatusTitle(507)),
                     "the disk filled while the export was written (" +
                         std::string(e.what()) +
                         "); the partial file was removed")
          .WithMember("reason", "disk_full");
    }
    throw;
  }
  const int fd = ::open(temp.path().c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0)
    throw std::system_error(errno, std::generic_category(),
                            "opening " + temp.path().string());
  auto stream = std::make_shared<UnlinkedFileStream>(fd);
  // ~TempPath unlinks the name; the descriptor keeps the bytes until sent.
  Response r;
  r.status = 200;
  r.content_type = "application/x-hdf5";
  r.stream = std::move(stream);
  r.headers.emplace_back("Content-Disposition",
                         "attachment; filename=\"" + id + ".nde\"");
  return r;
}

/// The export of a weld inspection (WeldContent).
Response ExportWeldNde(storage::Database& db, const storage::JobRecord& job) {
  // A failed or cancelled inspection's A-scans stop part-way.
  if (job.state != storage::JobState::kCompleted)
    throw ApiError::NotFound("job '" + job.id + "' is " +
                             std::string(storage::ToString(job.state)) +
                             "; only a completed inspection exports");
  storage::ScanSource source(db, job.id);
  storage::ScanRepository scans(source.db());
  const auto info = scans.Info(job.id);
  if (!info) throw ApiError::NotFound("job '" + job.id + "' has no A-scans");
  NdeContent content;
  const NdeScanDescription description =
      WeldContent(job, *info, scans, content);
  content.setup_json = NdeSetupJson(description).dump();
  content.properties_json =
      NdePropertiesJson(
          storage::FormatTimestamp(std::chrono::system_clock::now()))
          .dump();
  content.private_attributes = {
      {"job_id", job.id},
      {"cscan_peak",
       "gate A is the whole record: a node's largest |count| in % of full "
       "scale and its time"},
      {"v_period_mm", 0.0},
      {"node_assignment",
       "each record to the nearest (u, v) = (s, y) node, each coordinate "
       "rounded half up; a node holds its nearest record's A-scan"}};
  return WriteAndServe(db, content, *info, scans, job.id);
}

/// GET /api/v1/jobs/{id}/export.nde
RouteDoc ExportNdeDoc() {
  return {
      .summary =
          "A completed scan job's A-scans and C-scans as an NDE open format "
          "file (HDF5 4.3.0; docs/nde-export.md)",
      .tag = "results",
      .responses = {
          {200,
           "The .nde file (HDF5): Properties, /Public/Setup, the A-scans, "
           "their status and the gate's C-scans on the (u, v) grid of "
           "cscan.json, the records' exact positions under /Private/utcell",
           "application/x-hdf5",
           {{"type", "string"}, {"format", "binary"}}},
          {404, "No such job, or it has no C-scans (it did not complete)",
           "application/problem+json"},
          {409, "The job has not finished", "application/problem+json"},
          {422,
           "The job is neither a through-transmission scan job nor a "
           "pulse-echo weld inspection",
           "application/problem+json"},
          {507,
           "The disk has no room for the file (before it is written, with "
           "estimate_bytes and available_bytes, or found full while "
           "writing); nothing partial is sent and the temporary file is "
           "removed",
           "application/problem+json"}}};
}

Response ExportNde(ApiContext& context, Request& request) {
  const std::string& id = request.path_params.at("id");
  const storage::JobRecord job = RequireExportableJob(context, id);
  storage::Database& db = context.database();
  if (job.mode == kWeldMode) return ExportWeldNde(db, job);
  storage::ArtifactRepository artifacts(db);
  const nlohmann::json imaging = StoredJson(artifacts, id, "imaging.json");
  const imaging::Cscan amplitude =
      CscanFromJson(StoredJson(artifacts, id, "cscan.json"));
  const imaging::Cscan tof =
      CscanFromJson(StoredJson(artifacts, id, "cscan_tof.json"));
  double trigger_rate_hz = 0.0;
  if (artifacts.Stat(id, "acquisition.json")) {
    trigger_rate_hz = StoredJson(artifacts, id, "acquisition.json")
                          .value("trigger_rate_hz", 0.0);
  }
  const nlohmann::json spec = nlohmann::json::parse(job.request_json);
  nlohmann::json shape = nlohmann::json::object();
  if (job.part_id) {
    storage::PartRepository parts(db);
    if (auto part = parts.Get(*job.part_id, /*with_mesh=*/false)) {
      const nlohmann::json part_spec = nlohmann::json::parse(part->spec_json);
      shape = part_spec.value("shape", nlohmann::json::object());
      if (!shape.contains("type")) shape["type"] = part->shape_type;
    }
  }

  storage::ScanSource source(db, id);
  storage::ScanRepository scans(source.db());
  const auto info = scans.Info(id);
  if (!info) throw ApiError::NotFound("job '" + id + "' has no A-scans");
  const storage::AcquisitionSettings settings =
      storage::DecodeAcquisitionSettings(info->settings_json);

  NdeContent content;
  NdeGrid& g = content.grid;
  g.u0_mm = amplitude.grid.u0_mm;
  g.v0_mm = amplitude.grid.v0_mm;
  g.pitch_u_mm = amplitude.grid.pitch_u_mm;
  g.pitch_v_mm = amplitude.grid.pitch_v_mm;
  g.width = amplitude.grid.width;
  g.height = amplitude.grid.height;
  if (shape.value("type", "") == "tube")
    g.v_period_mm = std::numbers::pi * shape.value("outer_diameter_mm", 0.0);
  const nlohmann::json scan = spec.value("scan", nlohmann::json::object());
  g.lines_along_u = scan.value("scan_axis", "u") != "v";

  // The C-scans as the format has them: the peak in % of full scale (the
  // grid's dB are relative to the sound area's reference, itself re full
  // scale) and the time in s.
  const double reference_db = imaging.value("reference_db_re_full_scale", 0.0);
  NdeGateCscans gate{.name = "Gate A"};
  gate.peak_percent.resize(amplitude.values.size());
  gate.time_s.resize(tof.values.size());
  for (std::size_t k = 0; k < amplitude.values.size(); ++k) {
    gate.peak_percent[k] =
        100.0 * std::pow(10.0, (amplitude.values[k] + reference_db) / 20.0);
  }
  for (std::size_t k = 0; k < tof.values.size(); ++k)
    gate.time_s[k] = tof.values[k] * 1e-6;
  content.gates.push_back(std::move(gate));
  content.full_scale_counts = settings.full_scale_counts;

  const nlohmann::json gate_json =
      imaging.value("gate", nlohmann::json::object());
  NdeScanDescription description{
      .settings = settings,
      .shape = shape,
      .surface = scan.value("surface", settings.surface),
      .grid = g,
      .gate_start_us = gate_json.value("start_us", 0.0),
      .gate_length_us = gate_json.value("length_us", 0.0),
      .gate_threshold_percent_fsh =
          gate_json.value("threshold_percent_fsh", 0.0),
      .trigger_rate_hz = trigger_rate_hz};
  content.setup_json = NdeSetupJson(description).dump();
  content.properties_json =
      NdePropertiesJson(
          storage::FormatTimestamp(std::chrono::system_clock::now()))
          .dump();
  content.private_attributes = {
      {"job_id", id},
      {"reference_db_re_full_scale", reference_db},
      {"cscan_peak",
       "100 * 10^((cscan.json value + reference_db_re_full_scale) "
       "/ 20) % of full scale"},
      {"v_period_mm", g.v_period_mm},
      {"node_assignment",
       "each record to the nearest (u, v) node, each coordinate rounded half "
       "up; a node holds its nearest record's A-scan"}};

  return WriteAndServe(db, content, *info, scans, id);
}

}  // namespace

int RemoveStaleNdeExports(const std::string& database_path) {
  if (database_path.empty() || database_path == ":memory:" ||
      database_path.starts_with("file:"))
    return 0;
  std::filesystem::path dir =
      std::filesystem::path(database_path).parent_path();
  if (dir.empty()) dir = ".";
  const std::string prefix = ExportPrefix(database_path);
  int removed = 0;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (name.starts_with(prefix) && name.ends_with(".nde") &&
        std::filesystem::remove(e.path(), ec))
      ++removed;
  }
  return removed;
}

void RegisterNdeRoutes(Router& router, ApiContext& context) {
  AddRoutes(
      router, context,
      {{"GET", "/api/v1/jobs/{id}/export.nde", ExportNdeDoc(), ExportNde}});
}

}  // namespace utcell::api
