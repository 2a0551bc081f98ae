#include "api/program_routes.h"

#include <fcntl.h>
#include <unistd.h>
#include <zip.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "api/openapi.h"
#include "api/route_table.h"
#include "api/validate.h"
#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "engine/programs/val3_writer.h"
#include "hw/cell_plan.h"
#include "hw/motion.h"
#include "hw/streamed_program.h"
#include "storage/artifact_repository.h"
#include "storage/job_repository.h"
#include "storage/trajectory_file.h"

namespace utcell::api {
namespace {

constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
constexpr std::size_t kWindow = 4096;

// --- a temporary file streamed as the response body -----------------------

/// Streams a file (already unlinked: it goes with its descriptor) a MiB a
/// poll.
class FileStream final : public StreamSource {
 public:
  explicit FileStream(int fd) : fd_(fd) {}
  ~FileStream() override { ::close(fd_); }
  FileStream(const FileStream&) = delete;
  FileStream& operator=(const FileStream&) = delete;
  State Poll(std::string& out) override {
    char buf[1 << 16];
    std::size_t got = 0;
    while (got < (1u << 20)) {
      const ssize_t n = ::read(fd_, buf, sizeof buf);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) return State::kEnd;
      out.append(buf, static_cast<std::size_t>(n));
      got += static_cast<std::size_t>(n);
    }
    return State::kData;
  }

 private:
  int fd_;
};

/// An unlinked temporary file (tmpfile(3)); closed at destruction unless
/// released.
struct TempFile {
  std::FILE* f = std::tmpfile();
  TempFile() {
    if (!f) throw std::runtime_error("cannot create a temporary file");
  }
  ~TempFile() {
    if (f) std::fclose(f);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  void Write(std::string_view s) {
    if (std::fwrite(s.data(), 1, s.size(), f) != s.size())
      throw std::runtime_error("writing a temporary file failed");
  }
  /// The file from its start as a response stream (takes the descriptor).
  std::shared_ptr<StreamSource> Stream() {
    if (std::fflush(f) != 0) throw std::runtime_error("flush failed");
    const int fd = ::dup(::fileno(f));
    if (fd < 0) throw std::runtime_error("dup failed");
    std::fclose(f);
    f = nullptr;
    if (::lseek(fd, 0, SEEK_SET) != 0) {
      ::close(fd);
      throw std::runtime_error("seek failed");
    }
    return std::make_shared<FileStream>(fd);
  }
};

Response Streamed(std::string content_type, std::shared_ptr<StreamSource> s,
                  std::string filename) {
  Response r;
  r.status = 200;
  r.content_type = std::move(content_type);
  r.stream = std::move(s);
  r.headers.emplace_back("Content-Disposition",
                         "attachment; filename=\"" + filename + "\"");
  return r;
}

// --- the stored trajectory, a window at a time ------------------------------

kinematics::OpwModel ModelByName(const std::string& name) {
  if (name == "RX160") return kinematics::Rx160();
  if (name == "RX160L") return kinematics::Rx160L();
  if (name == "TX90XL") return kinematics::Tx90Xl();
  if (name == "TX90L") return kinematics::Tx90L();
  if (name == "TX90") return kinematics::Tx90();
  throw ApiError::Unprocessable(
      "/id", "the plan's robot model " + name + " has no VAL3 export");
}

Eigen::Isometry3d PoseAt(const storage::ArtifactReader& reader,
                         std::uint64_t offset) {
  double m[12];
  reader.Read(offset, std::as_writable_bytes(std::span(m)));
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) X.matrix()(r, c) = m[4 * r + c];
  }
  return X;
}

/// A dual-robot plan's trajectory.bin as the export reads it.
struct PlanSource {
  storage::JobRecord job;
  nlohmann::json request;
  storage::ArtifactReader reader;
  storage::TrajectoryLayout layout;
  kinematics::OpwModel model[2];
  Eigen::Isometry3d X_flange_tool[2];
};

/// One window of points: lines, (u, v), positioner angles and both arms'
/// joints.
struct Window {
  std::vector<std::int32_t> line;
  std::vector<double> u, v, theta;
  std::vector<double> q[2];
  std::vector<double> tool_W;  // master X_W_tool, 12 a point (when stored)
  void Read(const PlanSource& p, std::size_t first, std::size_t k,
            bool tool_poses = false) {
    using L = storage::TrajectoryLayout;
    std::vector<std::byte> frames(k * L::kPointBytes);
    p.reader.Read(p.layout.points_offset + first * L::kPointBytes, frames);
    line.resize(k);
    u.resize(k);
    v.resize(k);
    for (std::size_t i = 0; i < k; ++i) {
      const std::byte* f = frames.data() + i * L::kPointBytes;
      std::memcpy(&line[i], f, 4);
      std::memcpy(&u[i], f + 4, 8);
      std::memcpy(&v[i], f + 12, 8);
    }
    theta.assign(k, 0.0);
    if (p.layout.positioner_offset) {
      p.reader.Read(*p.layout.positioner_offset + first * 8,
                    std::as_writable_bytes(std::span(theta)));
    }
    for (int r = 0; r < 2; ++r) {
      q[r].resize(6 * k);
      p.reader.Read(p.layout.robots[r].joints_offset + first * L::kJointBytes,
                    std::as_writable_bytes(std::span(q[r])));
    }
    if (tool_poses) {
      tool_W.resize(12 * k);
      p.reader.Read(
          *p.layout.robots[0].tool_poses_offset + first * L::kPoseBytes,
          std::as_writable_bytes(std::span(tool_W)));
    }
  }
  kinematics::Joints Q(int r, std::size_t i) const {
    return kinematics::Joints(q[r].data() + 6 * i);
  }
};

/// The plan's points as the controllers' programs read them, a window at a
/// time (hw::PlannedPointOf's fields; the positioner angle 0: a plan whose
/// positioner turns is not read this way).
class StoredPoints final : public hw::PointSource {
 public:
  explicit StoredPoints(const PlanSource& plan) : plan_(plan) {}
  std::size_t size() const override { return plan_.layout.points; }
  void Read(std::size_t first, std::span<hw::PlannedPoint> out) override {
    if (first > size() || out.size() > size() - first)
      throw std::out_of_range("StoredPoints::Read past the end");
    window_.Read(plan_, first, out.size());
    for (std::size_t j = 0; j < out.size(); ++j) {
      hw::PlannedPoint& pt = out[j];
      pt = hw::PlannedPoint{};
      pt.q_master = window_.Q(0, j);
      pt.q_slave = window_.Q(1, j);
      pt.u_mm = window_.u[j];
      pt.v_mm = window_.v[j];
      pt.line = window_.line[j];
      pt.acquire = window_.line[j] >= 0;
    }
  }

 private:
  const PlanSource& plan_;
  Window window_;
};

/// The job, which must be a completed plan of the dual-robot cell. 404
/// unknown, 409 not finished (or cancelled), 422 failed or not such a plan.
PlanSource OpenPlan(ApiContext& context, const Request& request) {
  const std::string& id = request.path_params.at("id");
  storage::JobRepository jobs(context.database());
  auto job = jobs.Get(id);
  if (!job) throw ApiError::NotFound("no job with id '" + id + "'");
  const std::string state(storage::ToString(job->state));
  if (job->state == storage::JobState::kFailed) {
    std::string why = job->error_json.value_or("{}");
    try {
      auto e = nlohmann::json::parse(why);
      if (e.contains("message")) why = e["message"].get<std::string>();
    } catch (const nlohmann::json::exception&) {
    }
    throw ApiError::Unprocessable(
        "/id", "job '" + id + "' failed, so it has no programs: " + why);
  }
  if (job->state != storage::JobState::kCompleted) {
    throw ApiError::Conflict("job '" + id + "' is " + state +
                             "; its programs exist once it has completed");
  }
  std::optional<storage::ArtifactReader> reader =
      storage::ArtifactReader::Open(context.database(), id, "trajectory.bin");
  if (!reader) {
    throw ApiError::Unprocessable(
        "/id", "job '" + id + "' (" + job->mode +
                   ") has no planned trajectory of the dual-robot cell");
  }
  storage::TrajectoryLayout layout;
  try {
    layout = storage::ReadTrajectoryLayout(
        reader->size(), [&](std::uint64_t o, std::span<std::byte> out) {
          reader->Read(o, out);
        });
  } catch (const std::exception& e) {
    throw ApiError::Unprocessable(
        "/id",
        std::string("the job's trajectory does not decode: ") + e.what());
  }
  if (layout.robots.size() != 2 || layout.robots[0].role != "master" ||
      layout.robots[1].role != "slave" || layout.points == 0) {
    throw ApiError::Unprocessable(
        "/id", "job '" + id + "' has no master and slave trajectory");
  }
  PlanSource p{*job, nlohmann::json::object(), std::move(*reader), layout, {},
               {}};
  try {
    p.request = nlohmann::json::parse(job->request_json);
  } catch (const nlohmann::json::exception&) {
  }
  for (int r = 0; r < 2; ++r) {
    p.model[r] = ModelByName(p.layout.robots[r].model);
    p.X_flange_tool[r] =
        PoseAt(p.reader, p.layout.robots[r].fixed_poses_offset +
                             storage::TrajectoryLayout::kPoseBytes);
  }
  return p;
}

double RequestNumber(const nlohmann::json& request, const char* block,
                     const char* field, double fallback) {
  const auto b = request.find(block);
  if (b == request.end() || !b->is_object()) return fallback;
  const auto f = b->find(field);
  return f != b->end() && f->is_number() ? f->get<double>() : fallback;
}

std::string CellText(const nlohmann::json& request) {
  const auto c = request.find("cell");
  if (c == request.end() || !c->is_object()) return "dual_staubli";
  std::string out;
  for (const char* key : {"preset", "id", "version", "master_tool"}) {
    const auto f = c->find(key);
    if (f == c->end()) continue;
    if (!out.empty()) out += ", ";
    out.append(key);
    out.push_back(' ');
    out.append(f->is_string() ? f->get<std::string>() : f->dump());
  }
  return out.empty() ? "dual_staubli" : out;
}

// --- val3.zip
// -----------------------------------------------------------------

/// A point's TCP in its robot's base.
Eigen::Isometry3d BaseTool(const PlanSource& p, int r,
                           const kinematics::Joints& q) {
  return kinematics::ForwardKinematics(p.model[r], q) * p.X_flange_tool[r];
}

/// The first pass: the runs, and per robot its TCP path and fastest turn on
/// the lines against the surface path, which give mScan.
struct Survey {
  std::vector<programs::Val3Run> runs;
  double surface_mm = 0;
  double path_mm[2] = {0, 0};
  double turn_deg_per_surface_mm[2] = {0, 0};
  bool positioner_turns = false;
};

Survey SurveyPlan(const PlanSource& p) {
  Survey s;
  Window w;
  const std::size_t n = p.layout.points;
  std::int32_t prev_line = 0;
  double prev_u = 0, prev_v = 0, theta0 = 0;
  Eigen::Isometry3d prev_X[2];
  for (std::size_t first = 0; first < n; first += kWindow) {
    const std::size_t k = std::min(kWindow, n - first);
    w.Read(p, first, k);
    for (std::size_t j = 0; j < k; ++j) {
      const std::size_t i = first + j;
      const int line = w.line[j] >= 0 ? w.line[j] : -1;
      if (i == 0) theta0 = w.theta[j];
      if (std::abs(w.theta[j] - theta0) > 1e-9) s.positioner_turns = true;
      if (s.runs.empty() || s.runs.back().line != line) {
        s.runs.push_back({i, i, line});
      } else {
        s.runs.back().last = i;
      }
      Eigen::Isometry3d X[2] = {BaseTool(p, 0, w.Q(0, j)),
                                BaseTool(p, 1, w.Q(1, j))};
      if (i > 0 && line >= 0 && line == prev_line) {
        const double duv = std::hypot(w.u[j] - prev_u, w.v[j] - prev_v);
        s.surface_mm += duv;
        for (int r = 0; r < 2; ++r) {
          s.path_mm[r] += (X[r].translation() - prev_X[r].translation()).norm();
          const double turn =
              Eigen::AngleAxisd(prev_X[r].linear().transpose() * X[r].linear())
                  .angle() *
              kDegPerRad;
          if (duv > 1e-9) {
            s.turn_deg_per_surface_mm[r] =
                std::max(s.turn_deg_per_surface_mm[r], turn / duv);
          }
        }
      }
      prev_line = line;
      prev_u = w.u[j];
      prev_v = w.v[j];
      prev_X[0] = X[0];
      prev_X[1] = X[1];
    }
  }
  return s;
}

/// The applications of both robots, from the survey and the request.
std::vector<programs::Val3Application> Applications(const PlanSource& p,
                                                    const Survey& s) {
  const double speed = RequestNumber(p.request, "scan", "speed_mm_per_s", 50);
  const double pitch =
      RequestNumber(p.request, "scan", "sampling_pitch_mm", 1.0);
  std::string part = p.job.part_id.value_or("(deleted)");
  std::vector<programs::Val3Application> apps;
  for (int r = 0; r < 2; ++r) {
    programs::Val3Application a;
    a.role = r == 0 ? "master" : "slave";
    a.model = p.layout.robots[r].model;
    a.job_id = p.job.id;
    a.part = part;
    a.cell = CellText(p.request);
    a.tool = programs::Val3PoseOf(p.X_flange_tool[r]);
    a.points = p.layout.points;
    a.runs = s.runs;
    a.positioner = s.positioner_turns;
    // Each arm's TCP speed so that both take a line's surface path in the
    // same time: the scan speed on the surface times the arm's path per
    // surface mm (a robot's own path differs: inside or outside a tube).
    const double ratio = s.surface_mm > 0 ? s.path_mm[r] / s.surface_mm : 1.0;
    a.scan.tvel_mm_per_s = std::max(0.01, speed * ratio);
    // The fastest turn a line needs at that speed, a quarter above it so
    // that rvel never slows the line; at least 10°/s.
    a.scan.rvel_deg_per_s =
        std::max(10.0, 1.25 * s.turn_deg_per_surface_mm[r] * speed);
    // Blending as the emulated controllers do (hw::MotionLimits: 1 mm,
    // at most half a segment): half the arm's pitch on its path.
    const double arm_pitch = pitch * ratio;
    a.scan.leave_mm = a.scan.reach_mm =
        std::max(0.001, std::min(hw::MotionLimits{}.blend_mm, 0.5 * arm_pitch));
    // The approach: a movej at a tenth of the nominal joint speeds, no blend.
    a.approach.vel_pct = a.approach.accel_pct = a.approach.decel_pct = 10;
    a.approach.tvel_mm_per_s = 250;
    a.approach.rvel_deg_per_s = 45;
    a.approach.blend = "off";
    a.approach.leave_mm = a.approach.reach_mm = 0;
    apps.push_back(std::move(a));
  }
  return apps;
}

struct ZipCloser {
  void operator()(zip_t* z) const {
    if (z) zip_discard(z);
  }
};

void AddToZip(zip_t* z, const std::string& name, zip_source_t* src) {
  if (!src)
    throw std::runtime_error("zip source: " + std::string(zip_strerror(z)));
  if (zip_file_add(z, name.c_str(), src, ZIP_FL_ENC_UTF_8) < 0) {
    zip_source_free(src);
    throw std::runtime_error("zip add " + name + ": " + zip_strerror(z));
  }
}

RouteDoc Val3ZipDoc() {
  return {.summary =
              "VAL3 applications of a planned scan, one per robot (master/, "
              "slave/), for Stäubli SRS (VAL3 7 or later)",
          .tag = "programs",
          .responses = {
              {200,
               "A zip: master/ and slave/, each with ROLE.pjx, "
               "start.pgx, stop.pgx, scan.pgx and ROLE.dtx "
               "(docs/programs.md)",
               "application/zip",
               {{"type", "string"}, {"format", "binary"}}},
              {404, "No such job", "application/problem+json"},
              {409, "The job has not completed", "application/problem+json"},
              {422,
               "The job failed (the reason is given) or has no "
               "dual-robot trajectory",
               "application/problem+json"}}};
}

Response GetVal3Zip(ApiContext& context, Request& request) {
  const PlanSource p = OpenPlan(context, request);
  const Survey survey = SurveyPlan(p);
  const std::vector<programs::Val3Application> apps = Applications(p, survey);

  // The data files, written a window of points at a time.
  TempFile dtx[2];
  {
    std::vector<programs::Val3DataWriter> writers;
    for (int r = 0; r < 2; ++r) {
      writers.emplace_back(apps[r],
                           [&f = dtx[r]](std::string_view s) { f.Write(s); });
      writers.back().Begin();
    }
    Window w;
    const std::size_t n = p.layout.points;
    for (std::size_t first = 0; first < n; first += kWindow) {
      const std::size_t k = std::min(kWindow, n - first);
      w.Read(p, first, k);
      for (std::size_t j = 0; j < k; ++j) {
        for (int r = 0; r < 2; ++r) {
          const kinematics::Joints q = w.Q(r, j);
          writers[r].Point(programs::Val3PoseOf(BaseTool(p, r, q)),
                           programs::Val3ConfigOf(p.model[r], q));
        }
      }
    }
    // The master's positioner angles, when it turns (a third pass, over
    // the angles alone).
    if (writers[0].has_axis()) {
      std::vector<double> theta;
      for (std::size_t first = 0; first < n; first += kWindow) {
        const std::size_t k = std::min(kWindow, n - first);
        theta.resize(k);
        p.reader.Read(*p.layout.positioner_offset + first * 8,
                      std::as_writable_bytes(std::span(theta)));
        for (double t : theta) writers[0].Axis(t * kDegPerRad);
      }
    }
    for (auto& wr : writers) wr.End();
  }

  // The zip, in a temporary file of its own (libzip writes it at close).
  std::string path =
      (std::filesystem::temp_directory_path() / "utcell-val3-XXXXXX.zip")
          .string();
  const int fd = ::mkstemps(path.data(), 4);
  if (fd < 0) throw std::runtime_error("cannot create the zip's file");
  ::close(fd);
  struct Unlink {
    std::string path;
    ~Unlink() { std::remove(path.c_str()); }
  } unlink_at_end{path};
  int err = 0;
  std::unique_ptr<zip_t, ZipCloser> z(
      zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &err));
  if (!z) throw std::runtime_error("zip_open failed");
  std::vector<std::unique_ptr<std::string>> texts;  // alive until zip_close
  for (int r = 0; r < 2; ++r) {
    const programs::Val3Application& a = apps[r];
    if (zip_dir_add(z.get(), a.role.c_str(), ZIP_FL_ENC_UTF_8) < 0)
      throw std::runtime_error("zip_dir_add failed");
    const std::pair<std::string, std::string> files[] = {
        {a.role + ".pjx", programs::Val3ProjectXml(a)},
        {"start.pgx", programs::Val3StartXml(a)},
        {"stop.pgx", programs::Val3StopXml(a)},
        {"scan.pgx", programs::Val3ScanXml(a)}};
    for (const auto& [name, text] : files) {
      texts.push_back(std::make_unique<std::string>(text));
      AddToZip(z.get(), a.role + "/" + name,
               zip_source_buffer(z.get(), texts.back()->data(),
                                 texts.back()->size(), 0));
    }
    std::fflush(dtx[r].f);
    std::rewind(dtx[r].f);
    // zip_source_filep takes the FILE (libzip closes it).
    zip_source_t* src = zip_source_filep(z.get(), dtx[r].f, 0, -1);
    if (src) dtx[r].f = nullptr;
    AddToZip(z.get(), a.role + "/" + a.role + ".dtx", src);
  }
  if (zip_close(z.get()) < 0)
    throw std::runtime_error(std::string("zip_close: ") +
                             zip_strerror(z.get()));
  z.release();  // closed
  const int zfd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (zfd < 0) throw std::runtime_error("cannot reopen the zip");
  return Streamed("application/zip", std::make_shared<FileStream>(zfd),
                  "utcell-" + p.job.id + "-val3.zip");
}

// --- joints.csv
// ---------------------------------------------------------------

RouteDoc JointsCsvDoc() {
  return {.summary =
              "A robot's joint targets per plan point, or its setpoints at "
              "the controller's cycle",
          .tag = "programs",
          .query = {{"robot",
                     "string",
                     "The robot (default master)",
                     false,
                     "master",
                     {"master", "slave"}},
                    {"cycle_ms", "number",
                     "The controller's cycle (ms, 0.5 to 1000): the setpoints "
                     "of the controllers' timing law (hw/motion.h) every cycle "
                     "instead of the targets",
                     false, 4}},
          .responses = {
              {200,
               "text/csv: index,line,j1_deg..j6_deg (the targets), or with "
               "cycle_ms t_s,s_mm,j1_deg..j6_deg (the setpoints)",
               "text/csv",
               {{"type", "string"}}},
              {404, "No such job", "application/problem+json"},
              {409, "The job has not completed", "application/problem+json"},
              {422,
               "A bad robot or cycle_ms, a failed job or one without a "
               "dual-robot trajectory, or setpoints of a plan that turns the "
               "positioner",
               "application/problem+json"}}};
}

void AppendJoints(std::string& out, const kinematics::Joints& q) {
  char buf[160];
  const int n =
      std::snprintf(buf, sizeof buf, ",%.10g,%.10g,%.10g,%.10g,%.10g,%.10g\n",
                    q[0] * kDegPerRad, q[1] * kDegPerRad, q[2] * kDegPerRad,
                    q[3] * kDegPerRad, q[4] * kDegPerRad, q[5] * kDegPerRad);
  out.append(buf, static_cast<std::size_t>(n));
}

Response GetJointsCsv(ApiContext& context, Request& request) {
  const std::string robot = request.Query("robot").value_or("master");
  if (robot != "master" && robot != "slave")
    throw ApiError::Unprocessable("/query/robot", "must be master or slave");
  const std::optional<double> cycle_ms =
      QueryNumber(request, "cycle_ms", {.min = 0.5, .max = 1000});
  const PlanSource p = OpenPlan(context, request);
  const int r = robot == "master" ? 0 : 1;
  const std::size_t n = p.layout.points;
  TempFile csv;
  std::string out;
  Window w;
  if (!cycle_ms) {
    csv.Write("index,line,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n");
    for (std::size_t first = 0; first < n; first += kWindow) {
      const std::size_t k = std::min(kWindow, n - first);
      w.Read(p, first, k);
      out.clear();
      for (std::size_t j = 0; j < k; ++j) {
        out += std::to_string(first + j) + "," + std::to_string(w.line[j]);
        AppendJoints(out, w.Q(r, j));
      }
      csv.Write(out);
    }
    return Streamed("text/csv", csv.Stream(),
                    "utcell-" + p.job.id + "-" + robot + "-joints.csv");
  }
  // The setpoints: the emulated controllers' streamed programs
  // (hw::ProgramWindow: BuildPrograms' waypoints and TimingLaw's profile, bit
  // for bit, a window at a time), sampled every cycle as a controller samples
  // its law. The bases in W follow from the stored tool poses; a positioner
  // that turns the part during the scan would need its axis, which
  // trajectory.bin does not keep.
  if (!p.layout.robots[0].tool_poses_offset ||
      !p.layout.robots[1].tool_poses_offset)
    throw ApiError::Unprocessable("/id",
                                  "the plan's tool poses are not stored");
  // A scan on uploaded programs ran their VAL3 motion (hw/program_execution.h),
  // not the raster's time law these setpoints would follow.
  if (p.request.is_object() && p.request.contains("motion") &&
      !p.request["motion"].is_null())
    throw ApiError::Unprocessable(
        "/query/cycle_ms",
        "the job ran on uploaded programs, executed with VAL3's motion; "
        "their setpoints are not exported (the targets are, without "
        "cycle_ms; report.json's motion gives the setpoints' count)");
  if (p.layout.positioner_offset) {
    double theta0 = 0;
    for (std::size_t first = 0; first < n; first += kWindow) {
      const std::size_t k = std::min(kWindow, n - first);
      w.theta.resize(k);
      p.reader.Read(*p.layout.positioner_offset + first * 8,
                    std::as_writable_bytes(std::span(w.theta)));
      if (first == 0) theta0 = w.theta[0];
      for (double theta : w.theta) {
        if (std::abs(theta - theta0) > 1e-9) {
          throw ApiError::Unprocessable(
              "/query/cycle_ms",
              "the plan turns the part on the positioner; its setpoints are "
              "not exported (the targets are, without cycle_ms)");
        }
      }
    }
  }
  hw::PlannedMotion m;
  m.master_model = p.model[0];
  m.slave_model = p.model[1];
  m.X_FMTM = p.X_flange_tool[0];
  m.X_FSTS = p.X_flange_tool[1];
  w.Read(p, 0, 1);
  m.X_WM = PoseAt(p.reader, *p.layout.robots[0].tool_poses_offset) *
           BaseTool(p, 0, w.Q(0, 0)).inverse();
  m.X_WS = PoseAt(p.reader, *p.layout.robots[1].tool_poses_offset) *
           BaseTool(p, 1, w.Q(1, 0)).inverse();
  auto source = std::make_shared<StoredPoints>(p);
  const hw::MotionLimits limits;
  std::optional<hw::ProgramWindow> window;
  try {
    m.speed_mm_per_s = 1.0;
    const double ratio = hw::MasterPathPerSurfaceMm(m, *source);
    m.speed_mm_per_s =
        RequestNumber(p.request, "scan", "speed_mm_per_s", 50) * ratio;
    hw::ProgramSurvey survey = hw::SurveyPrograms(m, limits, *source);
    window.emplace(m, limits, source, survey);
  } catch (const std::exception& e) {
    throw ApiError::Unprocessable(
        "/id", std::string("the plan's programs do not build: ") + e.what());
  }
  const int reader = window->AddReader();
  const hw::ProgramArm arm =
      r == 0 ? hw::ProgramArm::kMaster : hw::ProgramArm::kSlave;
  const double dt = *cycle_ms / 1000.0;
  const double duration = window->duration_s();
  const auto cycles = static_cast<std::uint64_t>(std::ceil(duration / dt));
  csv.Write("t_s,s_mm,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg\n");
  for (std::uint64_t c = 0; c <= cycles; ++c) {
    const double t = std::min(duration, static_cast<double>(c) * dt);
    const double s = window->PathAt(reader, t);
    char buf[64];
    const int len = std::snprintf(buf, sizeof buf, "%.6f,%.9g", t, s);
    out.append(buf, static_cast<std::size_t>(len));
    AppendJoints(out, window->JointsAt(arm, window->PositionAtPath(reader, s)));
    window->Release(reader, t);
    if (out.size() > (1u << 20)) {
      csv.Write(out);
      out.clear();
    }
  }
  csv.Write(out);
  return Streamed("text/csv", csv.Stream(),
                  "utcell-" + p.job.id + "-" + robot + "-setpoints.csv");
}

}  // namespace

void RegisterProgramRoutes(Router& router, ApiContext& context) {
  AddRoutes(router, context,
            {
                {"GET", "/api/v1/jobs/{id}/programs/val3.zip", Val3ZipDoc(),
                 GetVal3Zip},
                {"GET", "/api/v1/jobs/{id}/programs/joints.csv", JointsCsvDoc(),
                 GetJointsCsv},
            });
}

}  // namespace utcell::api
