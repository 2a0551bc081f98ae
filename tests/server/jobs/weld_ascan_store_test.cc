#include "server/jobs/weld_ascan_store.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "storage/job_repository.h"
#include "storage/migrations.h"

namespace utcell::jobs {
namespace {

TEST(WeldScanRecordTest, TagsThePoseTheJointsAndTheSamples) {
  const welds::PoseFrame frame{Eigen::Vector3d(1, 2, 3),
                               Eigen::Vector3d(0, 0, -1),  // inward
                               Eigen::Vector3d(0, 2, 0.5)};
  const std::vector<std::int16_t> samples = {3, -2047, 12, 2047, 2047, -5};
  const storage::ScanRecord r =
      WeldScanRecord({.s_mm = 42.5, .y_mm = -13.0, .side = 1}, frame, 7,
                     {0.1, -0.2, 35.0, 1.5}, 2.25, samples, 2047);
  EXPECT_EQ(r.u_mm, 42.5);
  EXPECT_EQ(r.v_mm, -13.0);
  EXPECT_EQ(r.line, 7);
  EXPECT_EQ(r.time_s, 2.25);
  EXPECT_EQ(r.p_W_TM, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(r.joints_master_rad,
            (std::array<double, 6>{0.1, -0.2, 35.0, 1.5, 0.0, 0.0}));
  // z the outward normal, x across the weld (its part along the surface).
  const Eigen::Matrix3d R =
      Eigen::Quaterniond(r.q_W_TM[0], r.q_W_TM[1], r.q_W_TM[2], r.q_W_TM[3])
          .toRotationMatrix();
  EXPECT_TRUE(R.col(2).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  EXPECT_TRUE(R.col(0).isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
  EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
  EXPECT_EQ(r.min_count, -2047);
  EXPECT_EQ(r.max_count, 2047);
  EXPECT_EQ(r.saturated_samples, 3);
  EXPECT_EQ(r.flags, hw::kRecordSaturated);
  const storage::ScanRecord quiet = WeldScanRecord(
      {}, frame, 0, {}, 0.0, std::vector<std::int16_t>{1, -1}, 2047);
  EXPECT_EQ(quiet.flags, 0u);
  EXPECT_EQ(quiet.saturated_samples, 0);
}

TEST(WeldAscanStoreTest, StoresEveryRecordInChunksInOrder) {
  storage::Database db = storage::OpenAndMigrate(":memory:");
  storage::JobRepository jobs(db);
  jobs.Insert({.mode = "pulse_echo_weld", .request_json = "{}"});
  JobContext context(
      *jobs.ClaimNext(), nlohmann::json::object(), db, [] { return false; },
      [](const storage::JobRecord&) {});
  constexpr int kSamples = 5;
  WeldAscanStore store(context, R"({"mode":"pulse_echo_weld"})", kSamples, 7,
                       storage::SampleCompression::kBitpack, 0, 3);
  for (int i = 0; i < 7; ++i) {
    storage::ScanRecord r;
    r.u_mm = i;
    r.v_mm = -i;
    std::vector<std::int16_t> s(kSamples);
    for (int j = 0; j < kSamples; ++j)
      s[j] = static_cast<std::int16_t>(i * 10 + j);
    store.Add(r, s);
  }
  // Two chunks of 3 are stored, the seventh record waits for Finish.
  EXPECT_EQ(store.stored(), 6);
  store.Finish();
  EXPECT_EQ(store.stored(), 7);
  storage::ScanRepository scans(db);
  const auto info = scans.Info(context.job().id);
  ASSERT_TRUE(info);
  EXPECT_EQ(info->records_stored, 7);
  EXPECT_EQ(info->chunks, 3);
  EXPECT_EQ(info->compression, storage::SampleCompression::kBitpack);
  for (int i = 0; i < 7; ++i) {
    const auto a = scans.Get(context.job().id, i);
    ASSERT_TRUE(a);
    EXPECT_EQ(a->record.u_mm, i);
    EXPECT_EQ(a->samples[4], i * 10 + 4);
  }
  EXPECT_FALSE(scans.Get(context.job().id, 7));
  const auto near = scans.Nearest(context.job().id, 4.2, -4.1);
  ASSERT_TRUE(near);
  EXPECT_EQ(near->index, 4);
}

}  // namespace
}  // namespace utcell::jobs
