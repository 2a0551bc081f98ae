#include "server/jobs/weld_ascan_store.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "storage/quota.h"

namespace utcell::jobs {
namespace {

constexpr double kDeg = 57.29577951308232;

// The job's scan file, created afresh (an earlier run's is removed), or
// nothing on a database without scan files.
std::optional<storage::Database> OpenFile(JobContext& context,
                                          std::uint64_t max_db_bytes) {
  storage::Database& db = context.db();
  const storage::ScanFiles files(db.filename());
  if (!files.enabled()) {
    // A database without scan files (in memory) holds the scan itself; an
    // earlier run's cannot survive the server, so there is none.
    return std::nullopt;
  }
  files.Remove(context.job().id);
  std::uint64_t cap = 0;
  if (max_db_bytes > 0) {
    storage::ApplyQuota(db, max_db_bytes);
    if (const auto free = storage::QuotaFreeBytes(db))
      cap = std::max<std::uint64_t>(1, *free);
  }
  return files.OpenForWriting(context.job().id, cap);
}

}  // namespace

storage::ScanRecord WeldScanRecord(const welds::ProbePose& pose,
                                   const welds::PoseFrame& frame, int line,
                                   const std::array<double, 4>& joints,
                                   double time_s,
                                   std::span<const std::int16_t> samples,
                                   int full_scale_counts) {
  storage::ScanRecord r;
  r.time_s = time_s;
  r.line = line;
  r.u_mm = pose.s_mm;
  r.v_mm = pose.y_mm;
  // The probe's frame: x across the weld towards the beam, z the outward
  // normal (frame.normal points inward), y completing it.
  const Eigen::Vector3d z = -frame.normal.normalized();
  const Eigen::Vector3d x =
      (frame.across - frame.across.dot(z) * z).normalized();
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  const Eigen::Quaterniond q(R);
  r.p_W_TM = {frame.exit_point.x(), frame.exit_point.y(), frame.exit_point.z()};
  r.q_W_TM = {q.w(), q.x(), q.y(), q.z()};
  for (int j = 0; j < 4; ++j) r.joints_master_rad[j] = joints[j];
  int lo = 0, hi = 0, saturated = 0;
  for (std::int16_t s : samples) {
    lo = std::min<int>(lo, s);
    hi = std::max<int>(hi, s);
    if (std::abs(s) >= full_scale_counts) ++saturated;
  }
  r.min_count = static_cast<std::int16_t>(lo);
  r.max_count = static_cast<std::int16_t>(hi);
  r.saturated_samples = saturated;
  if (saturated > 0) r.flags |= hw::kRecordSaturated;
  return r;
}

nlohmann::json WeldSettingsJson(const ultrasound::AngleBeamProbe& probe,
                                const ultrasound::AngleBeam& beam) {
  const ultrasound::AngleBeamGeometry& g = beam.geometry();
  return {
      {"u", "s_mm: arc length along the weld"},
      {"v", "y_mm: the probe's exit point offset from the weld centre line"},
      {"line", "sweep"},
      {"master_tool",
       "the probe: exit point, x across the weld towards the "
       "beam, z the outward surface normal"},
      {"master_joints", {"q1_rad", "q2_rad", "d3_mm", "q4_rad"}},
      {"refracted_angle_deg", g.refracted_rad * kDeg},
      {"wave",
       probe.mode == ultrasound::WaveMode::kShear ? "shear" : "longitudinal"},
      {"wedge",
       {{"angle_deg", g.incident_rad * kDeg},
        {"velocity_m_per_s", probe.wedge.velocity_m_per_s},
        {"density_kg_per_m3", probe.wedge.density_kg_per_m3},
        {"height_mm", probe.wedge.height_mm},
        {"exit_offset_mm", g.exit_offset_mm},
        {"delay_us", g.wedge_delay_us}}}};
}

WeldAscanStore::WeldAscanStore(JobContext& context,
                               const std::string& settings_json,
                               int samples_per_record,
                               std::int64_t records_expected,
                               storage::SampleCompression compression,
                               std::uint64_t max_db_bytes,
                               std::size_t chunk_records)
    : context_(context),
      file_(OpenFile(context, max_db_bytes)),
      db_(file_ ? *file_ : context.db()),
      scans_(db_),
      samples_per_record_(static_cast<std::size_t>(samples_per_record)),
      chunk_records_(std::max<std::size_t>(1, chunk_records)),
      commit_bytes_(file_ ? storage::kScanCommitBytes : 0) {
  storage::Transaction tx(db_);
  scans_.Create(context.job().id, settings_json, samples_per_record,
                records_expected, compression);
  tx.Commit();
  records_.reserve(chunk_records_);
  samples_.reserve(chunk_records_ * samples_per_record_);
}

void WeldAscanStore::Add(const storage::ScanRecord& record,
                         std::span<const std::int16_t> samples) {
  records_.push_back(record);
  samples_.insert(samples_.end(), samples.begin(), samples.end());
  if (records_.size() >= chunk_records_) Flush();
}

void WeldAscanStore::Flush() {
  if (records_.empty()) return;
  if (!tx_) tx_.emplace(db_);
  try {
    scans_.AppendChunk(context_.job().id, stored_, records_, samples_);
  } catch (...) {
    tx_.reset();
    throw;
  }
  stored_ += static_cast<std::int64_t>(records_.size());
  pending_bytes_ += samples_.size() * sizeof(std::int16_t);
  records_.clear();
  samples_.clear();
  if (pending_bytes_ >= commit_bytes_) {
    tx_->Commit();
    tx_.reset();
    pending_bytes_ = 0;
  }
}

void WeldAscanStore::Finish() {
  Flush();
  if (tx_) {
    tx_->Commit();
    tx_.reset();
  }
}

}  // namespace utcell::jobs
