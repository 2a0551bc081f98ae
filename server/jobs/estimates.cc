#include "server/jobs/estimates.h"

#include <sys/statvfs.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "api/live_scan.h"
#include "api/problem.h"
#include "api/program_zip.h"
#include "engine/cell/checks.h"
#include "engine/cell/pairing.h"
#include "hw/acquisition.h"
#include "hw/program_execution.h"
#include "server/jobs/live_gates.h"
#include "server/jobs/spill_file.h"
#include "storage/quota.h"
#include "storage/scan_file.h"
#include "storage/trajectory_writer.h"

namespace utcell::jobs {
namespace {

/// Free bytes on the file system that holds the database (max when unknown,
/// e.g. in memory).
std::uint64_t FreeDiskBytes(storage::Database& db) {
  if (db.is_memory()) return UINT64_MAX;
  const std::filesystem::path dir =
      std::filesystem::path(db.filename()).parent_path();
  struct statvfs st {};
  if (statvfs(dir.c_str(), &st) != 0) return UINT64_MAX;
  return static_cast<std::uint64_t>(st.f_bavail) * st.f_frsize;
}

}  // namespace

planning::EstimateLimits ScanLimits(const api::ApiContext& context) {
  return {.max_points = static_cast<std::int64_t>(std::min<std::uint64_t>(
              context.limits.max_scan_points, INT64_MAX)),
          .max_ascan_bytes = static_cast<std::int64_t>(std::min<std::uint64_t>(
              context.limits.max_ascan_bytes, INT64_MAX))};
}

std::size_t ChunkRecords(double samples_per_record, std::size_t max_records) {
  const std::size_t most = std::max<std::size_t>(max_records, 1);
  const double fit = std::floor(static_cast<double>(kMaxChunkSampleBytes) /
                                (2.0 * std::max(samples_per_record, 1.0)));
  if (fit >= static_cast<double>(most)) return most;
  return std::max<std::size_t>(static_cast<std::size_t>(fit), 1);
}

double JobMemoryEstimate::peak() const {
  return std::max({planning, cell_setup, scanning, imaging});
}

nlohmann::json JobMemoryEstimate::json() const {
  // Whole bytes while an int64 holds them (a number past that: the counts
  // are checked against the point limits first, so only by misuse).
  const auto bytes = [](double x) -> nlohmann::json {
    if (x < 9.2e18) return static_cast<std::int64_t>(x);
    return x;
  };
  return {{"peak_bytes", bytes(peak())},
          {"planning_bytes", bytes(planning)},
          {"cell_setup_bytes", bytes(cell_setup)},
          {"scanning_bytes", bytes(scanning)},
          {"imaging_bytes", bytes(imaging)}};
}

std::optional<ExecutedProgramsEstimate> EstimateExecutedPrograms(
    const std::string& summary_json, double cycle_s) {
  const nlohmann::json summary =
      nlohmann::json::parse(summary_json, nullptr, /*allow_exceptions=*/false);
  if (!summary.is_object() || !summary.contains("robots") || !(cycle_s > 0))
    return std::nullopt;
  ExecutedProgramsEstimate e;
  for (const char* robot : {"master", "slave"}) {
    const nlohmann::json& r = summary["robots"].value(robot, nlohmann::json());
    if (!r.is_object() || !r.contains("movel_seconds") ||
        !r["movel_seconds"].is_number() || !r.contains("targets") ||
        !r["targets"].is_number() || !r.contains("moves") ||
        !r["moves"].is_object())
      return std::nullopt;
    const double moves =
        r["moves"].value("movel", 0.0) + r["moves"].value("movej", 0.0);
    e.targets = std::max(e.targets, moves);
    e.setpoints =
        std::max(e.setpoints, 1.1 * r["movel_seconds"].get<double>() / cycle_s);
  }
  e.setpoints += 2.0 * e.targets;
  return e;
}

ProgramImportEstimate EstimateProgramImport(const std::string& summary_json,
                                            std::int64_t zip_bytes) {
  const double zip = static_cast<double>(std::max<std::int64_t>(zip_bytes, 0));
  const nlohmann::json summary =
      nlohmann::json::parse(summary_json, nullptr, /*allow_exceptions=*/false);
  double texts = 0, reader = 0;
  bool counted = summary.is_object() && summary.contains("robots") &&
                 summary["robots"].is_object();
  for (const char* robot : {"master", "slave"}) {
    if (!counted) break;
    const nlohmann::json& r = summary["robots"].value(robot, nlohmann::json());
    counted = r.is_object() && r.contains("extracted_bytes") &&
              r["extracted_bytes"].is_number() && r.contains("points") &&
              r["points"].is_number() && r.contains("steps") &&
              r["steps"].is_number();
    if (!counted) break;
    texts += r["extracted_bytes"].get<double>();
    reader += r["points"].get<double>() * kImportBytesPerPoint +
              r["steps"].get<double>() * kImportBytesPerStep;
  }
  if (!counted) {
    texts =
        std::min(kImportZipRatioBound * zip,
                 static_cast<double>(api::ProgramZipLimits{}.max_total_bytes));
    return {
        .bytes = texts + std::max(zip, kImportReaderBytesPerTextByte * texts),
        .from_zip = true};
  }
  return {.bytes = texts + std::max(zip, reader), .from_zip = false};
}

JobMemoryEstimate EstimateJobMemory(
    const planning::RasterEstimate& raster, bool scan,
    std::size_t chunk_records, bool points_in_memory,
    const std::optional<ExecutedProgramsEstimate>& executed,
    double program_import_bytes) {
  constexpr double kDouble = sizeof(double);
  const double points = raster.points + raster.lead_points;  // plan points
  JobMemoryEstimate m;
  // A trigger bit a point; two blocks of paired points (one paired while
  // the other is checked), one block's collisions and one section of its
  // encoding (PlanRasterScan), the pairing's sampled
  // points and the piece the spill file is copied in; the raster's points
  // two lines at a time (planning::RasterPointReader), its lines.
  const double line_points = raster.lines > 0 ? points / raster.lines : 0.0;
  const auto block = static_cast<std::size_t>(
      std::min(points, static_cast<double>(kPlanBlockPoints)));
  m.planning =
      points / 8.0 +
      static_cast<double>(block) * (2 * sizeof(cell::PairedPoint) +
                                    storage::kScanTrajectoryMaxPointBytes) +
      static_cast<double>(cell::TrajectoryChecker::BlockBytes(block)) +
      cell::PairingOptions{}.branch_samples * sizeof(cell::PairedPoint) +
      static_cast<double>(kSpillCopyPieceBytes) +
      2.0 * line_points *
          (sizeof(planning::RasterPoint) + sizeof(parts::LineSample)) +
      raster.lines * sizeof(planning::RasterLine);
  // Uploaded programs executed (server/jobs/program_motion.cc): the
  // setpoints, kept from the end of planning to the job's end, and while
  // they are computed both arms' moves (hw::ArmProgram) and the programs'
  // joints, tools, descriptors per move.
  double executed_bytes = 0.0;
  if (executed) {
    executed_bytes = executed->setpoints * sizeof(hw::ExecutedWaypoint) +
                     executed->targets * sizeof(double);
    m.planning += executed_bytes +
                  2.0 * executed->targets *
                      (sizeof(hw::ProgramMove) + sizeof(kinematics::Joints) +
                       sizeof(hw::MoveDescriptor) + 16.0);
  }
  // The uploaded programs read again (ProgramMotion): transient, in
  // planning only.
  m.program_import = std::max(program_import_bytes, 0.0);
  m.planning += m.program_import;
  if (!scan) return m;
  // The controllers run streamed programs: the window, its batch of points
  // read and their decoding, the same at any length, and the trigger bits.
  // A server without a database file holds the points themselves.
  m.cell_setup = static_cast<double>(hw::ProgramWindowBytes()) +
                 static_cast<double>(kTrajectoryReadBytes) +
                 points * (1.0 / 8.0 +
                           (points_in_memory ? sizeof(hw::PlannedPoint) : 0.0));
  // The acquisition's chunk buffers, each with its records, samples, the
  // storing thread's encoding of both and the records' gates for the
  // imaging (StoringSink::KeepGates; spilled to a file, not held).
  const hw::AcquisitionOptions acquisition;
  const auto buffers = static_cast<double>(hw::MaxChunkBuffers(
      acquisition, hw::AcquisitionWorkers(acquisition, true)));
  const double sample_bytes = 2.0 * raster.samples_per_ascan;
  // The live scan (api::LiveScan): each committed record gated, for the
  // live C-scan, until the job ends.
  const double live = raster.points * sizeof(api::LiveSample);
  m.scanning = m.cell_setup +
               buffers * static_cast<double>(chunk_records) *
                   (sizeof(hw::Record) + storage::kScanRecordBytes +
                    2.0 * sample_bytes + sizeof(LiveGate)) +
               live;
  // Per C-scan cell (about one per A-scan): two grids being built (a double
  // and a count each); then the two C-scans beside a double a cell (the
  // median's copy, the indications' arrays). The mesh and the text
  // artifacts are encoded a row at a time into their blobs.
  const double grids = 2 * (kDouble + sizeof(std::uint32_t));
  m.imaging = raster.points * std::max(grids, 3 * kDouble) + live;
  m.cell_setup += executed_bytes;
  m.scanning += executed_bytes;
  m.imaging += executed_bytes;
  return m;
}

void CheckJobMemory(const JobMemoryEstimate& memory, std::uint64_t max_bytes,
                    nlohmann::json& estimate_json) {
  estimate_json["memory"] = memory.json();
  if (max_bytes == 0 || memory.peak() <= static_cast<double>(max_bytes)) return;
  const auto mib = [](double bytes) {
    return std::to_string(static_cast<std::int64_t>(bytes / 1048576.0 + 0.5));
  };
  throw api::ApiError::Unprocessable(
      "/scan",
      "the job would need about " + mib(memory.peak()) +
          " MiB of memory at its peak (planning " + mib(memory.planning) +
          (memory.program_import > 0 ? " with the uploaded programs' import " +
                                           mib(memory.program_import)
                                     : std::string()) +
          ", cell set-up " + mib(memory.cell_setup) + ", scanning " +
          mib(memory.scanning) + ", imaging " + mib(memory.imaging) +
          " MiB), above the server's limit of " +
          mib(static_cast<double>(max_bytes)) +
          " MiB (--max-job-memory-bytes); scan a smaller region or at a "
          "coarser pitch")
      .WithMember("estimate", estimate_json);
}

ScanStorageEstimate EstimateScanStorage(
    const planning::RasterEstimate& estimate) {
  ScanStorageEstimate e;
  // Samples and records, with a margin for SQLite's pages and WAL.
  e.disk = static_cast<std::uint64_t>(
      estimate.ascan_bytes +
      estimate.points * static_cast<double>(kStoredRecordOverheadBytes));
  e.trajectory = storage::EstimateScanTrajectoryBytes(
      static_cast<std::size_t>(estimate.points + estimate.lead_points));
  // About a C-scan cell an A-scan.
  e.cscans = static_cast<std::uint64_t>(
      estimate.points * static_cast<double>(kCscanArtifactBytesPerCell));
  return e;
}

void CheckScanStorage(storage::Database& db, std::uint64_t max_db_bytes,
                      const ScanStorageEstimate& e,
                      const nlohmann::json& estimate_json) {
  ApplyQuota(db, max_db_bytes);
  const std::uint64_t free = FreeDiskBytes(db);
  const auto needed = static_cast<std::uint64_t>(1.1 * e.disk) +
                      3 * (e.trajectory + e.cscans) + (64u << 20);
  if (free < needed) {
    throw api::ApiError(507, "Insufficient Storage",
                        "the scan needs about " + std::to_string(needed) +
                            " bytes of disk and " + std::to_string(free) +
                            " are free where the database is; free space "
                            "or scan a smaller region / coarser pitch")
        .WithMember("estimate", estimate_json);
  }
  const auto quota_free = QuotaFreeBytes(db);
  if (!quota_free) return;
  const auto quota_needed =
      static_cast<std::uint64_t>(1.1 * e.disk) + e.trajectory + e.cscans;
  if (*quota_free < quota_needed) {
    throw api::ApiError(
        507, "Insufficient Storage",
        "the scan needs about " + std::to_string(quota_needed) +
            " bytes of the database quota (--max-db-bytes) and " +
            std::to_string(*quota_free) +
            " are left; delete finished jobs, raise the quota or scan "
            "a smaller region / coarser pitch")
        .WithMember("estimate", estimate_json);
  }
}

}  // namespace utcell::jobs
