#pragma once

// The A-scans of a pulse-echo weld inspection stored as the scan's A-scans
// are (storage/scan_repository.h, in the job's scan file), as the synthesis
// makes them: a chunk of records at a time, so the memory is one chunk's
// whatever the scan's length (docs/weld-inspection.md "Stored A-scans").
//
// The record layout is the dual-robot scans' (no schema change): (u, v) =
// (s, y), the weld arc length and the probe's sweep offset; line the sweep;
// the master tool's pose the probe's (its exit point, x across the weld
// towards the beam, z the surface's outward normal); the master's joints
// 0..3 the RRPR's (q1 rad, q2 rad, d3 mm, q4 rad), 4 and 5 zero; the slave's
// pose, joints and the positioner zero. The settings JSON says so in its
// "weld" member (WeldSettingsJson).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "engine/welds/weld_echoes.h"
#include "server/jobs/pipeline.h"
#include "storage/database.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {

/// The stored record of one weld A-scan: `pose` on the weld, its frame on
/// the part, `line` its sweep, the RRPR joints (q1, q2 rad, d3 mm, q4 rad),
/// its time in the plan, and the samples' statistics (saturated: |count| >=
/// full_scale_counts). Never throws.
storage::ScanRecord WeldScanRecord(const welds::ProbePose& pose,
                                   const welds::PoseFrame& frame, int line,
                                   const std::array<double, 4>& joints,
                                   double time_s,
                                   std::span<const std::int16_t> samples,
                                   int full_scale_counts);

/// What the "weld" member of a weld scan's settings JSON holds: the record
/// layout (which fields carry what), the probe's wedge and refracted angle.
nlohmann::json WeldSettingsJson(const ultrasound::AngleBeamProbe& probe,
                                const ultrasound::AngleBeam& beam);

/// Appends the records in chunks of `chunk_records` (one transaction each on
/// the main database, or about storage::kScanCommitBytes on a scan file).
class WeldAscanStore {
 public:
  /// Creates the job's scan (in a scan file of its own when the database has
  /// scan files, capped by what `max_db_bytes` leaves; a scan file left by an
  /// earlier run of the job is removed first: the mode is not resumable).
  /// Throws storage::Error.
  WeldAscanStore(JobContext& context, const std::string& settings_json,
                 int samples_per_record, std::int64_t records_expected,
                 storage::SampleCompression compression,
                 std::uint64_t max_db_bytes, std::size_t chunk_records);

  /// Adds one record and its samples (samples_per_record of them).
  void Add(const storage::ScanRecord& record,
           std::span<const std::int16_t> samples);
  /// Stores what is buffered and commits. Throws storage::Error.
  void Finish();
  std::int64_t stored() const { return stored_; }

 private:
  void Flush();

  JobContext& context_;
  std::optional<storage::Database> file_;
  storage::Database& db_;
  storage::ScanRepository scans_;
  std::size_t samples_per_record_;
  std::size_t chunk_records_;
  std::size_t commit_bytes_;
  std::vector<storage::ScanRecord> records_;
  std::vector<std::int16_t> samples_;
  std::optional<storage::Transaction> tx_;
  std::size_t pending_bytes_ = 0;
  std::int64_t stored_ = 0;
};

}  // namespace utcell::jobs
