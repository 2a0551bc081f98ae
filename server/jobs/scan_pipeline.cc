#include "server/jobs/scan_pipeline.h"

#include <malloc.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <thread>
#include <variant>
#include <vector>

#include "api/part_json.h"
#include "api/problem.h"
#include "api/scan_json.h"
#include "engine/cell/checks.h"
#include "engine/cell/pairing.h"
#include "engine/core/errors.h"
#include "engine/core/format.h"
#include "engine/planning/raster.h"
#include "engine/ultrasound/ascan.h"
#include "engine/ultrasound/materials.h"
#include "engine/ultrasound/through_transmission.h"
#include "hw/cell_plan.h"
#include "hw/program_execution.h"
#include "server/jobs/estimates.h"
#include "server/jobs/job_cell.h"
#include "server/jobs/live_gates.h"
#include "server/jobs/scan_imaging.h"
#include "server/jobs/storing_sink.h"
#include "storage/acquisition_settings.h"
#include "storage/artifact_repository.h"
#include "storage/checkpointer.h"
#include "storage/database.h"
#include "storage/program_repository.h"
#include "storage/quota.h"
#include "storage/scan_file.h"
#include "storage/trajectory_file.h"
#include "storage/trajectory_reader.h"

namespace utcell::jobs {
namespace {

/// The cap of a job's scan file under --max-db-bytes (0: none): what the
/// quota leaves, plus what the file already holds (a resumed job).
std::uint64_t ScanFileQuota(storage::Database& db,
                            const storage::ScanFiles& files,
                            std::string_view job_id,
                            std::uint64_t max_db_bytes) {
  if (max_db_bytes == 0) return 0;
  ApplyQuota(db, max_db_bytes);
  const auto free = QuotaFreeBytes(db);
  if (!free) return 0;
  std::error_code ec;
  const auto own = std::filesystem::file_size(files.PathOf(job_id), ec);
  return std::max<std::uint64_t>(1, *free + (ec ? 0 : own));
}

/// The beam distance (from the transmitting master probe's face) of the plane
/// a defect lies in: the master looks through the wall from its far side, so a
/// defect `depth` below the scanned surface lies (thickness − depth) into the
/// wall. A flat-bottom hole shadows at its bottom.
double DefectPlaneMm(const parts::Defect& d, double water_path_mm,
                     double thickness_mm) {
  return water_path_mm + (thickness_mm - d.depth_mm);
}

std::vector<hw::SceneDefect> SceneDefects(const parts::Part& part,
                                          const parts::Surface& surface) {
  std::vector<hw::SceneDefect> out;
  const auto at_depth = [&](const Eigen::Vector2d& uv, double depth) {
    const parts::SurfacePoint p = surface.Evaluate(uv.x(), uv.y());
    return Eigen::Vector3d(p.p_W - depth * p.n_W);
  };
  for (const parts::Defect& d : part.defects()) {
    if (d.surface != surface.name()) continue;
    hw::SceneDefect s;
    s.transmission = d.transmission;
    if (d.type == parts::DefectType::kPolygon) {
      s.shape = ultrasound::BeamDefect::Shape::kPolygon;
      for (const Eigen::Vector2d& vtx : d.vertices_mm)
        s.vertices_W.push_back(at_depth(vtx, d.depth_mm));
    } else {
      s.shape = ultrasound::BeamDefect::Shape::kDisc;
      s.center_W = at_depth(d.center_mm, d.depth_mm);
      s.diameter_mm = d.diameter_mm;
    }
    out.push_back(std::move(s));
  }
  return out;
}

ultrasound::ThroughTransmissionSetup AcousticSetup(const ScanPlan& plan) {
  const parts::Surface& surface = *plan.surface;
  const api::ProbeSpec& probe = plan.spec.ultrasound.probe;
  ultrasound::ThroughTransmissionSetup s;
  s.transmitter = {probe.frequency_mhz, probe.element_diameter_mm};
  s.receiver = s.transmitter;
  s.fractional_bandwidth = probe.bandwidth;
  s.water = *ultrasound::FindMaterial("water");
  s.wall.material = plan.part->material();
  s.wall.thickness_mm = surface.wall_thickness_mm();
  // The wall as the transmitting (master) probe sees it: entered from the far
  // side at the region's centre, normal = the scanned surface's outward
  // normal there (plane-parallel wall model, seed 000 §2.3).
  const planning::RasterPoint& mid = plan.mid_point;
  const parts::WallCrossing crossing = surface.CrossWall(mid.u_mm, mid.v_mm);
  s.wall.p_W_entry = crossing.exit_W;
  s.wall.n_W = Eigen::Vector3d(mid.tx, mid.ty, mid.tz).normalized();
  s.nominal_water_path_tx_mm = plan.water_path_mm;
  s.nominal_water_path_rx_mm = plan.water_path_mm;
  // Mid-wall: the plane the imaging stage sizes indications in.
  s.defect_planes_mm.push_back(plan.water_path_mm +
                               0.5 * surface.wall_thickness_mm());
  for (const parts::Defect& d : plan.part->defects()) {
    if (d.surface != surface.name()) continue;
    const double z =
        DefectPlaneMm(d, plan.water_path_mm, surface.wall_thickness_mm());
    const bool known =
        std::any_of(s.defect_planes_mm.begin(), s.defect_planes_mm.end(),
                    [&](double p) { return std::abs(p - z) < 0.25; });
    if (!known) s.defect_planes_mm.push_back(z);
  }
  return s;
}

/// Time of sample 0 before the expected direct arrival: a fifth of the record
/// (at most 4 µs), so the record also holds the first wall reverberations.
double PreTriggerUs(double record_length_us) {
  return std::min(4.0, 0.2 * record_length_us);
}

}  // namespace

namespace {

/// The cell's configuration (its motion without points) and the points.
struct CellSetup {
  hw::EmulatedCellConfig config;
  std::shared_ptr<hw::PointSource> points;
};

/// Consumes plan.triggers. The cell reads its points back from
/// trajectory.bin as it runs (StoredTrajectorySource), so that the programs
/// are never whole in memory (nor was the paired trajectory, which planning
/// computed a block at a time); a server without a database file (in memory)
/// holds the points instead.
CellSetup CellConfig(storage::Database& db, const std::string& job_id,
                     ScanPlan& plan, const hw::EmulationOptions& emulation) {
  CellSetup setup_out;
  hw::EmulatedCellConfig& c = setup_out.config;
  // What hw::CheckCellPlan found in the plan's points as they were planned.
  if (plan.motion_error) std::rethrow_exception(plan.motion_error);
  const std::size_t points = plan.points;
  std::vector<bool> triggers;
  triggers.swap(plan.triggers);
  if (storage::ScanFiles(db.filename()).enabled()) {
    storage::StoredTrajectoryPoints stored = storage::ReadStoredTrajectory(
        db.filename(), job_id, plan.cell, points, std::move(triggers));
    c.motion = hw::CellMotion(plan.cell, stored.first_positioner_rad,
                              plan.spec.scan.speed_mm_per_s);
    setup_out.points = std::move(stored.source);
  } else {
    c.motion = storage::MotionFromStoredTrajectory(
        db, job_id, plan.cell, points, plan.spec.scan.speed_mm_per_s);
    // Lead-in/out points are passed through without triggering.
    for (std::size_t i = 0; i < c.motion.points.size(); ++i)
      c.motion.points[i].acquire = c.motion.points[i].acquire && triggers[i];
    setup_out.points =
        std::make_shared<hw::VectorPointSource>(std::move(c.motion.points));
    c.motion.points.clear();
  }
  // The board's increment and the commanded speed are master-probe path on
  // the part; the request gives them on the scanned surface. They differ
  // where the master circles inside a bore (a tube scanned round).
  const double path_ratio = plan.master_path ? plan.master_path->Ratio()
                                             : hw::MasterPathPerSurfaceMm(
                                                   c.motion, *setup_out.points);
  c.motion.speed_mm_per_s = plan.spec.scan.speed_mm_per_s * path_ratio;
  // Uploaded programs: the controllers stream their setpoints (VAL3's
  // motion at the cell's cycle), the plan's points their targets.
  if (plan.executed)
    setup_out.points = std::make_shared<hw::ExecutedPointSource>(
        plan.executed, std::move(setup_out.points));
  // The planner spreads each line's points evenly (its actual pitch is at or
  // slightly above the requested one): trigger at the planned points.
  c.board.increment_mm = ActualSamplingPitchMm(plan) * path_ratio;
  c.pulser.gain_db = plan.spec.ultrasound.gain_db;
  c.digitizer.sample_rate_mhz = plan.spec.ultrasound.digitizer.sample_rate_mhz;
  c.digitizer.record_length_us =
      plan.spec.ultrasound.digitizer.record_length_us;
  ultrasound::ThroughTransmissionSetup setup = AcousticSetup(plan);
  if (c.motion.positioner) {
    // The positioner turns the part under still probes (a tube on its rotary
    // axis): the wall at the beam is the tangent plane of the patch the
    // positioner presents to the probes, fixed in the cell. The model gets it
    // at θ = 0 and the digitizer turns the probe poses back by θ.
    const auto* tube = std::get_if<parts::TubeShape>(&plan.part->shape());
    if (!tube)
      throw StageError("scanning",
                       "a turning positioner is only set up for tubes");
    const Eigen::Vector3d n_W0 =
        (cell::PartPlacement(plan.cell, 0.0).linear().transpose() *
         plan.cell.patch_normal_C)
            .normalized();
    const planning::RasterPoint& mid = plan.mid_point;
    setup.wall.n_W = n_W0;
    setup.wall.p_W_entry =
        Eigen::Vector3d(0, 0, mid.z_mm) +
        (0.5 * tube->outer_diameter_mm - tube->thickness_mm) * n_W0;
    c.scene.wall_in_cell_frame = true;
  }
  c.scene.model =
      std::make_shared<ultrasound::ThroughTransmissionModel>(std::move(setup));
  if (std::holds_alternative<parts::MeshShape>(plan.part->shape())) {
    // A free-form sheet: the wall at the beam is the local tangent plane.
    for (const auto& s : plan.part->surfaces())
      if (s.get() == plan.surface) c.scene.curved_wall = s;
  }
  c.scene.defects = SceneDefects(*plan.part, *plan.surface);
  c.scene.fractional_bandwidth = c.scene.model->setup().fractional_bandwidth;
  c.digitizer.delay_us = ultrasound::StartDelayForTimeOfFlightUs(
      c.scene.model->NominalTimeOfFlightUs(),
      PreTriggerUs(c.digitizer.record_length_us));
  c.emulation = emulation;
  // The fault's plan point, among executed programs' setpoints: the
  // master's arrival at (or pass of) that target.
  if (plan.executed && c.emulation.controller_stop_at_point) {
    const auto& w = plan.executed->waypoints;
    const auto at = std::find_if(w.begin(), w.end(), [&](const auto& x) {
      return x.kind == hw::WaypointKind::kTarget &&
             static_cast<int>(x.move) == *c.emulation.controller_stop_at_point;
    });
    if (at != w.end())
      c.emulation.controller_stop_at_point = static_cast<int>(at - w.begin());
  }
  // 4 / 1000.0 is the literal 0.004 (both correctly rounded): the preset's
  // controllers run as before.
  c.controller_cycle_s = plan.cell.cycle_ms / 1000.0;
  return setup_out;
}

// Resident set size of the process (bytes; 0 where /proc is missing).
std::int64_t ResidentBytes() {
  std::ifstream statm("/proc/self/statm");
  std::int64_t pages = 0, resident = 0;
  if (!(statm >> pages >> resident)) return 0;
  return resident * static_cast<std::int64_t>(sysconf(_SC_PAGESIZE));
}

nlohmann::json AcquisitionJson(const hw::AcquisitionResult& r,
                               hw::EmulatedCell& cell, std::int64_t resumed_at,
                               std::int64_t rss_before, std::int64_t rss_after,
                               double setup_s) {
  const hw::TriggerRateCheck rate = cell.rate_check();
  return {
      {"completed", r.completed},
      {"trigger_rate_hz", rate.required_hz},
      {"board_limit_hz", rate.board_limit_hz},
      {"prf_limit_hz", rate.prf_limit_hz},
      {"records", r.triggers},
      {"records_expected", cell.expected_records()},
      {"resumed_at_record", resumed_at},
      {"missed_triggers", r.missed_triggers},
      {"merged_increments", r.merged_increments},
      {"prf_limited", r.prf_limited},
      {"saturated", r.saturated},
      {"no_signal", r.no_signal},
      {"cell_time_s", r.cell_time_s},
      {"planned_duration_s", cell.planned_duration_s()},
      {"samples_per_record", r.samples_per_record},
      {"timing",
       {{"setup_s", setup_s},
        {"wall_s", r.wall_s},
        {"workers", r.workers},
        {"loop_cpu_s", r.loop_cpu_s},
        {"worker_cpu_s", r.worker_cpu_s},
        {"sink_cpu_s", r.sink_cpu_s},
        {"loop_wait_s", r.loop_wait_s},
        {"worker_wait_s", r.worker_wait_s},
        {"sink_wait_s", r.sink_wait_s}}},
      // The acquisition's memory is bounded (chunk buffers, caches):
      // the process's resident size before and after it.
      {"rss_bytes", {{"before", rss_before}, {"after", rss_after}}},
      {"diffraction_table_nodes", cell.digitizer().diffraction_table_nodes()},
      {"speed_limited_segments", cell.speed_limited_segments()}};
}

}  // namespace

storage::AcquisitionSettings AcquisitionSettingsOf(
    const hw::EmulatedCellConfig& config, const ScanPlan& plan,
    int samples_per_record) {
  const auto& setup = config.scene.model->setup();
  const auto material = [](const ultrasound::Material& m) {
    return storage::AcquisitionSettings::Material{m.name, m.velocity_m_per_s,
                                                  m.density_kg_per_m3};
  };
  storage::AcquisitionSettings s;
  s.mode = "through_transmission";
  s.transmitter = "master";
  s.frequency_mhz = setup.transmitter.frequency_mhz;
  s.element_diameter_mm = setup.transmitter.element_diameter_mm;
  s.bandwidth = setup.fractional_bandwidth;
  s.water_path_tx_mm = setup.nominal_water_path_tx_mm;
  s.water_path_rx_mm = setup.nominal_water_path_rx_mm;
  s.water = material(setup.water);
  s.wall_material = material(setup.wall.material);
  s.wall_thickness_mm = setup.wall.thickness_mm;
  s.surface = plan.spec.scan.surface;
  s.gain_db = config.pulser.gain_db;
  s.sample_rate_mhz = config.digitizer.sample_rate_mhz;
  s.record_length_us = config.digitizer.record_length_us;
  s.start_us = config.digitizer.delay_us;
  s.samples_per_record = samples_per_record;
  s.nominal_time_of_flight_us = config.scene.model->NominalTimeOfFlightUs();
  s.sampling_pitch_mm = plan.spec.scan.raster.sampling_pitch_mm;
  s.step_pitch_mm = plan.spec.scan.raster.step_pitch_mm;
  s.bits = hw::kDigitizerBits;
  s.full_scale_counts = (1 << (hw::kDigitizerBits - 1)) - 1;
  return s;
}

namespace {

/// What a through-transmission scan asks of the cell's devices: board
/// increments it can count, and a trigger rate the board and the pulser keep
/// up with. Records the first problem in `v`; returns whether there was none.
bool CheckScanOnDevices(api::Validator& v, const api::ScanJobSpec& spec) {
  const api::ScanSpec& scan = spec.scan;
  if (scan.raster.sampling_pitch_mm < hw::kBoardMinIncrementMm) {
    v.Error("/scan/sampling_pitch_mm",
            "the position board triggers at increments of at least " +
                FormatNumber(hw::kBoardMinIncrementMm) + " mm");
    return false;
  }
  // One A-scan per sampling pitch at the scan speed: the board samples the
  // encoders at 10 kHz and the pulser fires at most at its PRF.
  const hw::TriggerRateCheck rate =
      hw::CheckTriggerRate(scan.speed_mm_per_s, scan.raster.sampling_pitch_mm,
                           hw::kBoardMaxSampleRateHz, hw::kPulserMaxPrfHz);
  if (!rate.ok()) {
    v.Error("/scan/speed_mm_per_s",
            "the scan needs " + FormatNumber(rate.required_hz) +
                " A-scans per second (speed / sampling pitch), above the " +
                (rate.exceeds_prf
                     ? "pulser's PRF of " + FormatNumber(rate.prf_limit_hz)
                     : "board's trigger rate of " +
                           FormatNumber(rate.board_limit_hz)) +
                " Hz; lower the speed or coarsen the sampling pitch");
    return false;
  }
  return true;
}

}  // namespace

api::JobMode ScanJobMode() {
  api::JobMode mode;
  mode.resumable = true;
  mode.admit = [](api::Validator& v, const nlohmann::json&,
                  const api::ApiContext& context) {
    api::JobAdmission admission;
    api::ScanJobSpec spec;
    const bool decoded = api::DecodeJobSpec(v, spec);
    if (spec.part_id.empty()) return admission;
    auto part = api::LoadPart(context.database(), spec.part_id);
    admission.part_id = spec.part_id;
    std::optional<storage::ProgramRecord> programs;
    if (!spec.motion_program_id.empty()) {
      programs = storage::ProgramRepository(context.database())
                     .Get(spec.motion_program_id, /*with_zip=*/false);
      if (!programs) {
        v.Error("/motion/program_id", "no uploaded programs with id '" +
                                          spec.motion_program_id +
                                          "' (POST /api/v1/programs)");
        return admission;
      }
    }
    if (!api::CheckScanOnPart(v, spec.scan, *part) || !decoded ||
        !CheckScanOnDevices(v, spec) ||
        !AdmitCell(v, context.database(), spec.cell, spec.ultrasound, *part,
                   spec.part_id))
      return admission;
    const planning::RasterEstimate estimate =
        api::EstimateAndCheck(spec, *part, ScanLimits(context));
    if (estimate.samples_per_ascan < 1) {
      v.Error("/ultrasound/record_length_us",
              "holds no sample at " +
                  FormatNumber(spec.ultrasound.digitizer.sample_rate_mhz) +
                  " MHz; lengthen the record or raise the sample rate");
      return admission;
    }
    const ScanStorageEstimate bytes = EstimateScanStorage(estimate);
    nlohmann::json json = api::EstimateJson(estimate);
    json["disk_bytes"] = static_cast<std::int64_t>(bytes.disk);
    json["trajectory_bytes"] = bytes.trajectory;
    json["cscan_bytes"] = bytes.cscans;
    // Uploaded programs: their setpoints at the cell's cycle, counted from
    // the upload's summary.
    std::optional<ExecutedProgramsEstimate> executed;
    if (const auto dims = CellPartDimensions(*part); programs && dims) {
      executed = EstimateExecutedPrograms(
          programs->summary_json,
          JobCell(context.database(), spec.cell, *dims, spec.part_id).cycle_ms /
              1000.0);
      if (executed) json["executed_setpoints"] = executed->setpoints;
    }
    // And what planning holds while it reads them again (the zip extracted,
    // both robots read), from the summary or bounded from the zip's size.
    double program_import = 0;
    if (programs) {
      const ProgramImportEstimate import =
          EstimateProgramImport(programs->summary_json, programs->zip_bytes);
      program_import = import.bytes;
      json["program_import_bytes"] = static_cast<std::int64_t>(import.bytes);
      if (import.from_zip) json["program_import_from_zip_size"] = true;
    }
    CheckJobMemory(
        EstimateJobMemory(
            estimate, /*scan=*/true,
            ChunkRecords(estimate.samples_per_ascan,
                         ScanPipeline::Options{}.chunk_records),
            !storage::ScanFiles(context.database().filename()).enabled(),
            executed, program_import),
        context.limits.max_job_memory_bytes, json);
    CheckScanStorage(context.database(), context.limits.max_db_bytes, bytes,
                     json);
    admission.spec = api::EncodeJobSpec(spec);
    admission.estimate = std::move(json);
    return admission;
  };
  return mode;
}

namespace {

/// The cell set up for a planned scan: its programs, timing laws, devices
/// and acoustic model (engine errors are the scanning stage's).
std::unique_ptr<hw::EmulatedCell> SetUpCell(JobContext& context, ScanPlan& plan,
                                            const api::ScanJobSpec& spec) {
  return InStage("scanning", [&] {
    CellSetup setup = CellConfig(context.db(), context.job().id, plan,
                                 spec.emulation.options);
    return std::make_unique<hw::EmulatedCell>(std::move(setup.config),
                                              std::move(setup.points));
  });
}

/// Where a scan's records go and where it resumes: the job's scan file
/// (storage/scan_file.h), or the main database on an in-memory server and
/// for a job that began storing there before scan files existed.
struct ScanStore {
  std::optional<storage::Database> file;
  /// Where the records are: the scan file, or `main` (the job's database).
  storage::Database& db(storage::Database& main) { return file ? *file : main; }
  storage::SampleCompression compression = storage::SampleCompression::kNone;
  int zstd_level = storage::ScanRepository::kDefaultZstdLevel;
  std::int64_t start = 0;  ///< the first record to acquire
  /// Every record's gate, kept by the acquisition for the imaging.
  std::shared_ptr<const LiveGates> gates;
};

/// Opens (or creates, with the acquisition's settings) the job's scan and
/// finds the record it resumes at. Throws StageError("scanning") when the
/// stored scan does not match the job's checkpoint.
ScanStore OpenScanStore(JobContext& context, hw::EmulatedCell& cell,
                        const ScanPlan& plan,
                        const ScanPipeline::Options& options) {
  const auto expected = static_cast<std::int64_t>(cell.expected_records());
  const int samples_per_record = cell.digitizer().record_samples();
  storage::Database& db = context.db();
  ScanStore store;
  store.compression = options.compression;
  if (const storage::ScanFiles files(db.filename());
      files.enabled() && !storage::ScanRepository(db).Info(context.job().id)) {
    store.file = files.OpenForWriting(
        context.job().id,
        ScanFileQuota(db, files, context.job().id, options.max_db_bytes));
  }
  storage::Database& scan_db = store.db(db);
  storage::ScanRepository scans(scan_db);
  if (context.checkpoint())
    store.start = context.checkpoint()->value("records", std::int64_t{0});
  if (auto info = scans.Info(context.job().id)) {
    // A resumed job keeps the codec its scan was created with.
    store.compression = info->compression;
    store.zstd_level = info->zstd_level;
    // A scan file's own count is the checkpoint; the job's may lag it by the
    // last transaction (StoringSink), never lead it.
    if (store.file && info->records_stored >= store.start)
      store.start = info->records_stored;
    if (info->records_stored != store.start ||
        info->samples_per_record != samples_per_record)
      throw StageError(
          "scanning",
          "the stored scan (" + std::to_string(info->records_stored) +
              " records) does not match the job's checkpoint (" +
              std::to_string(store.start) + "); the job cannot resume");
    return store;
  }
  // A job checkpoint with no scan behind it: the scan file was lost with its
  // records (removed by hand, or a file system that did not keep it), so the
  // scan starts again from its first record.
  if (store.file) store.start = 0;
  storage::Transaction tx(scan_db);
  scans.Create(context.job().id,
               storage::EncodeAcquisitionSettings(AcquisitionSettingsOf(
                   cell.config(), plan, samples_per_record)),
               samples_per_record, expected, store.compression,
               store.zstd_level);
  tx.Commit();
  return store;
}

/// The acquisition: the cell runs its programs and every record is stored
/// (StoringSink), kept however the acquisition ends; then acquisition.json.
/// Throws Stopped on a stop request, StageError("scanning") when it failed.
void Acquire(JobContext& context, hw::EmulatedCell& cell, ScanStore& store,
             const ScanPipeline::Options& pipeline_options, double setup_s,
             const ScanPlan& plan, const api::ScanJobSpec& spec) {
  storage::Database& db = context.db();
  const auto expected = static_cast<std::int64_t>(cell.expected_records());
  context.SetState(storage::JobState::kScanning);
  context.Progress(store.start, std::max<std::int64_t>(expected, store.start));
  std::atomic<bool> cancel{false};
  storage::Database& scan_db = store.db(db);
  storage::ScanRepository scans(scan_db);
  StoringSink sink(context, scan_db, scans, store.compression, store.zstd_level,
                   expected, &cancel);
  sink.set_stored(store.start);
  // The records committed are live for the API (GET .../cscan/live.json, the
  // event stream's line events) while the scan runs.
  auto live = std::make_shared<api::LiveScan>(LiveScanLayoutOf(plan));
  const hw::EmulatedCellConfig& config = cell.config();
  sink.set_live(live, ScanGate(spec.imaging.gate, *config.scene.model),
                config.digitizer.delay_us, config.digitizer.sample_rate_mhz,
                (1 << (hw::kDigitizerBits - 1)) - 1,
                static_cast<std::size_t>(cell.digitizer().record_samples()));
  context.PublishLive(live);
  // The imaging reads these gates instead of decoding every record again: a
  // scan from its first record on a database file (a resumed one, or an
  // in-memory server, decodes the stored records).
  if (store.start == 0 && !db.is_memory())
    store.gates = sink.KeepGates(SpillDirectoryFor(db.filename()));
  auto clock = hw::MakeClock(cell.config().emulation.clock);
  hw::AcquisitionOptions options;
  options.chunk_records = ChunkRecords(cell.digitizer().record_samples(),
                                       pipeline_options.chunk_records);
  options.start_record = static_cast<std::uint64_t>(store.start);
  options.cancel = &cancel;
  // A paced (real-time) scan fills a chunk of 1024 records in tens of
  // seconds: the chunk being filled is handed on every 0.25 s, so progress
  // and the live results move at least every 0.5 s. A fast clock fills
  // chunks far quicker, and its chunks stay as they were.
  if (cell.config().emulation.clock == hw::ClockKind::kRealtime)
    options.flush_after_s = 0.25;
  // WAL checkpoints (copy into the database file, sync) on their own thread,
  // overlapping the acquisition instead of stalling the storing thread (a
  // scan file has no WAL, but the job's progress and artifacts go there).
  storage::BackgroundCheckpointer checkpointer(db);
  hw::AcquisitionResult result;
  const std::int64_t rss_before = ResidentBytes();
  // However the acquisition ends, what it acquired is kept.
  result = InStage(
      "scanning", [&] { return cell.Run(*clock, sink, options); },
      [&] {
        sink.CommitOrRollBack();
        return nlohmann::json{{"records_stored", sink.stored()}};
      });
  sink.Commit();
  if (result.cancelled) throw Stopped();
  if (!result.completed) {
    throw StageError("scanning", result.error,
                     {{"records_stored", sink.stored()}});
  }
  if (sink.stored() != static_cast<std::int64_t>(result.triggers)) {
    throw StageError("scanning",
                     "the acquisition reported " +
                         std::to_string(result.triggers) + " records but " +
                         std::to_string(sink.stored()) + " were stored");
  }
  context.Progress(sink.stored(), sink.stored());
  storage::ArtifactRepository artifacts(db);
  storage::Transaction tx(db);
  nlohmann::json acquisition = AcquisitionJson(
      result, cell, store.start, rss_before, ResidentBytes(), setup_s);
  // A stored cell's controllers' cycle, as they ran (the preset's
  // acquisition.json is as it was).
  if (!spec.cell.id.empty()) {
    acquisition["controller_cycle_ms"] = {
        {"master", cell.master().cycle_s() * 1000.0},
        {"slave", cell.slave().cycle_s() * 1000.0}};
  }
  artifacts.Put(context.job().id, "acquisition.json", "application/json",
                acquisition.dump());
  tx.Commit();
}

}  // namespace

void ScanPipeline::Run(JobContext& context) {
  context.SetState(storage::JobState::kPlanning);
  const api::ScanJobSpec spec =
      DecodeStoredJobSpec<api::ScanJobSpec>(context.request());
  // Planning reports its own progress (the fraction of its points, on the
  // event stream), then scanning its records'.
  context.set_stage_progress(true);
  ScanPlan plan = PlanRasterScan(context, spec, /*report_progress=*/true,
                                 /*defer_checkpoint=*/true, kPlanBlockPoints,
                                 /*overlap=*/true, spec.motion_program_id,
                                 spec.motion_own_points);
  context.set_stage_progress(false);
  // The plan's trajectory.bin (144 MB for the tube) is copied from the WAL
  // into the database file, and both synced, on a thread of their own while
  // this one sets up the cell (both take about 0.7 s); the acquisition starts
  // after it, so that it neither waits on the checkpoint nor shares the
  // cores and the disk with it.
  storage::CheckpointOnThread plan_checkpoint(context.db());
  if (context.ShouldStop()) throw Stopped();
  const auto setup_start = std::chrono::steady_clock::now();
  std::unique_ptr<hw::EmulatedCell> cell = SetUpCell(context, plan, spec);
  ScanStore store = OpenScanStore(context, *cell, plan, options_);
  plan_checkpoint.Wait();  // part of the set-up when it outlasts the cell's
  const double setup_s = std::chrono::duration<double>(
                             std::chrono::steady_clock::now() - setup_start)
                             .count();
  Acquire(context, *cell, store, options_, setup_s, plan, spec);
  if (context.ShouldStop()) throw Stopped();

  // Imaging needs the acoustic model alone: the cell's programs, timing law
  // and track (about 0.26 kB a point) go before it starts.
  const std::shared_ptr<const ultrasound::ThroughTransmissionModel> model =
      cell->config().scene.model;
  cell.reset();
  // What the plan and the acquisition freed goes back to the system: malloc
  // keeps it otherwise, in the arenas of the threads that freed it, and the
  // imaging stage's threads allocate from their own, so their buffers would
  // come on top of it (a peak RSS 5–11 MB above the acquisition's on the
  // tube, measured).
  malloc_trim(0);
  // The artifacts are capped at what the quota leaves beside the scan file.
  storage::Database& db = context.db();
  ApplyQuota(db, options_.max_db_bytes);
  context.SetState(storage::JobState::kImaging);
  // The imaging's steps are its own progress (on the event stream), as the
  // planning's.
  context.set_stage_progress(true);
  context.Progress(0, 4);
  InStage("imaging", [&] {
    BuildCscans(
        db, store.db(db), context.job().id, plan, *model, spec.imaging,
        [&](int done, int total) { context.Progress(done, total); },
        store.gates.get());
  });
  context.set_stage_progress(false);
}

}  // namespace utcell::jobs
