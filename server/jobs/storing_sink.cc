#include "server/jobs/storing_sink.h"

#include <Eigen/Geometry>
#include <array>

namespace utcell::jobs {

storage::ScanRecord ToStored(const hw::Record& r) {
  storage::ScanRecord s;
  s.time_s = r.time_s;
  s.line = r.line;
  s.flags = r.flags;
  s.u_mm = r.u_mm;
  s.v_mm = r.v_mm;
  s.positioner_rad = r.positioner_rad;
  const auto pose = [](const Eigen::Isometry3d& X, std::array<double, 3>* p,
                       std::array<double, 4>* q) {
    const Eigen::Quaterniond quat(X.rotation());
    *p = {X.translation().x(), X.translation().y(), X.translation().z()};
    *q = {quat.w(), quat.x(), quat.y(), quat.z()};
  };
  pose(r.X_WTM, &s.p_W_TM, &s.q_W_TM);
  pose(r.X_WTS, &s.p_W_TS, &s.q_W_TS);
  for (int j = 0; j < 6; ++j) {
    s.joints_master_rad[j] = r.q_master[j];
    s.joints_slave_rad[j] = r.q_slave[j];
  }
  s.merged_increments = r.merged_increments;
  s.saturated_samples = r.saturated_samples;
  s.min_count = r.min_count;
  s.max_count = r.max_count;
  return s;
}

}  // namespace utcell::jobs
