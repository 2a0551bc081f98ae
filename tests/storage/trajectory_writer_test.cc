#include "storage/trajectory_writer.h"

#include <gtest/gtest.h>

#include <climits>
#include <cstdint>
#include <string>

#include "api/context.h"
#include "engine/cell/cell.h"
#include "storage/trajectory_file.h"

namespace utcell::storage {
namespace {

// The largest plan the server takes (api::Limits::max_scan_points) has a
// trajectory.bin within SQLite's 2 GiB blob limit.
TEST(EstimateScanTrajectoryBytes, TheLargestPlanFitsInABlob) {
  const api::Limits limits;
  EXPECT_LT(EstimateScanTrajectoryBytes(limits.max_scan_points),
            std::uint64_t{INT_MAX});
  EXPECT_EQ(EstimateScanTrajectoryBytes(1000) - EstimateScanTrajectoryBytes(0),
            412'000u);
}

// A trajectory's fixed part and a block of points land where the decoder
// (storage/trajectory_file.h) reads them: the header, the count, each robot's
// tool pose, and each point's line, (u, v), frame, positioner angle, joints
// and tool in W.
TEST(ScanTrajectoryEncoder, WritesWhatTheDecoderReads) {
  cell::PartDimensions box;
  box.kind = cell::PartKind::kSemiEnclosedBox;
  box.length_mm = 520;
  box.width_mm = 500;
  box.height_mm = 400;
  box.thickness_mm = 12;
  const cell::CellModel cell =
      cell::DualStaubliPreset(box, cell::MasterTool::kExtensionArm);
  ScanTrajectoryEncoder encoder("x+", cell, {{"lines", 1}}, 2);
  std::string bytes(encoder.size(), '\0');
  const ScanTrajectoryEncoder::Sink sink = [&](std::uint64_t offset,
                                               std::string_view part) {
    ASSERT_LE(offset + part.size(), bytes.size());
    bytes.replace(offset, part.size(), part);
  };
  encoder.WriteFixed(sink);
  cell::DualTrajectory header;
  std::vector<cell::PairedPoint> block(2);
  for (int i = 0; i < 2; ++i) {
    block[i].point.line = 0;
    block[i].point.u_mm = 150 + i;
    block[i].point.v_mm = 200;
    block[i].point.X_WP.translation() = Eigen::Vector3d(520, 150 + i, 200);
    block[i].positioner_rad = 0.25 * i;
    for (int j = 0; j < 6; ++j) block[i].master.q[j] = 0.1 * j + i;
  }
  encoder.WriteBlock(header, 0, block, sink);
  EXPECT_THROW(encoder.WriteBlock(header, 1, block, sink), std::out_of_range);
  const StoredTrajectory t = DecodeTrajectory(bytes);
  ASSERT_EQ(t.size(), 2u);
  EXPECT_EQ(t.surface, "x+");
  EXPECT_EQ(t.meta["lines"], 1);
  EXPECT_EQ(t.u_mm[1], 151);
  EXPECT_EQ(t.X_W_point[1].translation().y(), 151);
  ASSERT_EQ(t.positioner_rad.size(), 2u);
  EXPECT_EQ(t.positioner_rad[1], 0.25);
  ASSERT_EQ(t.robots.size(), 2u);
  EXPECT_EQ(t.robots[0].role, "master");
  EXPECT_EQ(t.robots[0].joints_rad[1][5], 1.5);
  EXPECT_TRUE(t.robots[0].X_flange_tool.isApprox(cell.master_tool.X_FT));
  ASSERT_EQ(t.robots[1].X_W_tool.size(), 2u);
}

}  // namespace
}  // namespace utcell::storage
