#include "storage/trajectory_file.h"

#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <span>
#include <string>

namespace utcell::storage {
namespace {

StoredTrajectory Sample(size_t n, bool robots) {
  StoredTrajectory t;
  t.surface = "x+";
  t.meta = {{"lines", 2}};
  for (size_t i = 0; i < n; ++i) {
    t.line.push_back(static_cast<int32_t>(i / 3));
    t.u_mm.push_back(0.5 * i);
    t.v_mm.push_back(100 + i);
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = Eigen::AngleAxisd(0.01 * i, Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    X.translation() = Eigen::Vector3d(i, 2.0 * i, -1.0);
    t.X_W_point.push_back(X);
  }
  if (robots) {
    for (const char* role : {"master", "slave"}) {
      StoredTrajectory::Robot r;
      r.role = role;
      r.model = role == std::string("master") ? "RX160" : "TX90XL";
      r.X_W_base.translation() = Eigen::Vector3d(-1000, 250, 0);
      r.X_flange_tool.translation() = Eigen::Vector3d(0, 0, 150);
      for (size_t i = 0; i < n; ++i)
        r.joints_rad.push_back({0.1, 0.2, 0.3, 0.4, 0.5, 0.01 * i});
      t.robots.push_back(r);
    }
  }
  return t;
}

TEST(TrajectoryCodec, RoundTripIsExact) {
  for (bool robots : {false, true}) {
    StoredTrajectory t = Sample(7, robots);
    StoredTrajectory back = DecodeTrajectory(EncodeTrajectory(t));
    ASSERT_EQ(back.size(), 7u);
    EXPECT_EQ(back.surface, "x+");
    EXPECT_EQ(back.meta["lines"], 2);
    EXPECT_EQ(back.line, t.line);
    EXPECT_EQ(back.u_mm, t.u_mm);
    for (size_t i = 0; i < 7; ++i) {
      EXPECT_TRUE(back.X_W_point[i].isApprox(t.X_W_point[i], 0));
    }
    ASSERT_EQ(back.robots.size(), robots ? 2u : 0u);
    if (robots) {
      EXPECT_EQ(back.robots[1].model, "TX90XL");
      EXPECT_EQ(back.robots[0].joints_rad, t.robots[0].joints_rad);
      EXPECT_TRUE(
          back.robots[0].X_flange_tool.isApprox(t.robots[0].X_flange_tool, 0));
    }
  }
}

TEST(TrajectoryCodec, PositionerAnglesAndToolPosesRoundTrip) {
  // The optional sections: without their header flags the decoder would read
  // the angles as the first robot's base pose.
  StoredTrajectory t = Sample(5, true);
  for (size_t i = 0; i < 5; ++i) t.positioner_rad.push_back(0.1 * i - 0.2);
  for (auto& r : t.robots) {
    for (size_t i = 0; i < 5; ++i) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() =
          Eigen::Vector3d(10.0 * i, r.role == "master" ? 1 : -1, 3);
      r.X_W_tool.push_back(X);
    }
  }
  t.robots[1].X_W_tool.clear();  // one robot without them
  const StoredTrajectory back = DecodeTrajectory(EncodeTrajectory(t));
  EXPECT_EQ(back.positioner_rad, t.positioner_rad);
  ASSERT_EQ(back.robots.size(), 2u);
  EXPECT_TRUE(back.robots[0].X_W_base.isApprox(t.robots[0].X_W_base, 0));
  EXPECT_EQ(back.robots[0].joints_rad, t.robots[0].joints_rad);
  ASSERT_EQ(back.robots[0].X_W_tool.size(), 5u);
  for (size_t i = 0; i < 5; ++i)
    EXPECT_TRUE(
        back.robots[0].X_W_tool[i].isApprox(t.robots[0].X_W_tool[i], 0));
  EXPECT_TRUE(back.robots[1].X_W_tool.empty());
  EXPECT_EQ(back.robots[1].joints_rad, t.robots[1].joints_rad);
}

// A scan plan stored before the sections were flagged: the same bytes with a
// header without "positioner" and "tool_poses". Its size gives it away.
std::string WithoutFlags(const std::string& bytes) {
  std::uint64_t head_len = 0;
  std::memcpy(&head_len, bytes.data() + 8, 8);
  nlohmann::json head = nlohmann::json::parse(bytes.substr(16, head_len));
  head.erase("positioner");
  for (auto& r : head["robots"]) r.erase("tool_poses");
  const std::string text = head.dump();
  const std::uint64_t len = text.size();
  std::string out = bytes.substr(0, 8);
  out.append(reinterpret_cast<const char*>(&len), 8);
  out += text;
  out += bytes.substr(16 + head_len);
  return out;
}

TEST(TrajectoryCodec, UnflaggedScanPlansOfEarlierVersionsStillDecode) {
  StoredTrajectory t = Sample(6, true);
  for (size_t i = 0; i < 6; ++i) t.positioner_rad.push_back(0.05 * i);
  for (auto& r : t.robots) {
    for (size_t i = 0; i < 6; ++i) {
      Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
      X.translation() = Eigen::Vector3d(i, 2, 3);
      r.X_W_tool.push_back(X);
    }
  }
  const std::string old = WithoutFlags(EncodeTrajectory(t));
  ASSERT_EQ(old.find("tool_poses"), std::string::npos);
  const StoredTrajectory back = DecodeTrajectory(old);
  EXPECT_EQ(back.positioner_rad, t.positioner_rad);
  ASSERT_EQ(back.robots.size(), 2u);
  EXPECT_EQ(back.robots[1].joints_rad, t.robots[1].joints_rad);
  ASSERT_EQ(back.robots[1].X_W_tool.size(), 6u);
  EXPECT_TRUE(back.robots[1].X_W_tool[5].isApprox(t.robots[1].X_W_tool[5], 0));
  // A plan without the sections is not mistaken for one with them.
  const StoredTrajectory bare =
      DecodeTrajectory(EncodeTrajectory(Sample(6, true)));
  EXPECT_TRUE(bare.positioner_rad.empty());
  EXPECT_TRUE(bare.robots[0].X_W_tool.empty());
}

TEST(TrajectoryCodec, RefusesForeignAndTruncatedBytes) {
  EXPECT_THROW(DecodeTrajectory("not a trajectory at all"), std::runtime_error);
  std::string bytes = EncodeTrajectory(Sample(5, true));
  EXPECT_THROW(
      DecodeTrajectory(std::string_view(bytes).substr(0, bytes.size() - 9)),
      std::runtime_error);
  EXPECT_THROW(DecodeTrajectory(std::string_view(bytes).substr(0, 20)),
               std::exception);
}

// The layout names where each section lies: reading the sections at its
// offsets gives what DecodeTrajectory gives, and every cut of the bytes is
// refused, whatever section it falls in.
TEST(TrajectoryCodec, TheLayoutLocatesEverySection) {
  StoredTrajectory t = Sample(7, true);
  for (size_t i = 0; i < 7; ++i) t.positioner_rad.push_back(0.1 * i);
  for (size_t i = 0; i < 7; ++i) {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.translation() = Eigen::Vector3d(i, -2, 3);
    t.robots[0].X_W_tool.push_back(X);
  }
  const std::string bytes = EncodeTrajectory(t);
  std::size_t reads = 0;
  const auto read_from = [&](const std::string& b) {
    return [&b, &reads](std::uint64_t offset, std::span<std::byte> out) {
      ++reads;
      ASSERT_LE(offset + out.size(), b.size());
      std::memcpy(out.data(), b.data() + offset, out.size());
    };
  };
  const TrajectoryLayout layout =
      ReadTrajectoryLayout(bytes.size(), read_from(bytes));
  EXPECT_EQ(layout.points, 7u);
  EXPECT_EQ(layout.end, bytes.size());
  EXPECT_EQ(layout.header.value("surface", ""), "x+");
  ASSERT_TRUE(layout.positioner_offset);
  EXPECT_EQ(*layout.positioner_offset,
            layout.points_offset + 7 * TrajectoryLayout::kPointBytes);
  ASSERT_EQ(layout.robots.size(), 2u);
  EXPECT_EQ(layout.robots[0].role, "master");
  EXPECT_TRUE(layout.robots[0].tool_poses_offset);
  EXPECT_FALSE(layout.robots[1].tool_poses_offset);
  const auto at = [&](std::uint64_t offset, auto value) {
    std::memcpy(&value, bytes.data() + offset, sizeof value);
    return value;
  };
  for (size_t i = 0; i < 7; ++i) {
    const std::uint64_t p =
        layout.points_offset + i * TrajectoryLayout::kPointBytes;
    EXPECT_EQ(at(p, std::int32_t{}), t.line[i]);
    EXPECT_EQ(at(p + 4, 0.0), t.u_mm[i]);
    EXPECT_EQ(at(p + 12, 0.0), t.v_mm[i]);
    EXPECT_EQ(at(p + 20 + 3 * 8, 0.0), t.X_W_point[i].translation().x());
    EXPECT_EQ(at(*layout.positioner_offset + 8 * i, 0.0), t.positioner_rad[i]);
    for (int r = 0; r < 2; ++r)
      EXPECT_EQ(at(layout.robots[r].joints_offset +
                       i * TrajectoryLayout::kJointBytes + 5 * 8,
                   0.0),
                t.robots[r].joints_rad[i][5]);
    EXPECT_EQ(at(*layout.robots[0].tool_poses_offset +
                     i * TrajectoryLayout::kPoseBytes + 3 * 8,
                 0.0),
              double(i));
  }
  EXPECT_EQ(at(layout.robots[1].fixed_poses_offset + 11 * 8, 0.0), 0.0);
  EXPECT_EQ(at(layout.robots[1].fixed_poses_offset + 12 * 8 + 11 * 8, 0.0),
            150.0);      // X_flange_tool's z
  EXPECT_LE(reads, 4u);  // the magic, the header's length, header, count
  for (std::size_t cut = 0; cut < bytes.size(); ++cut) {
    const std::string part = bytes.substr(0, cut);
    EXPECT_THROW(ReadTrajectoryLayout(part.size(), read_from(part)),
                 std::exception)
        << "cut at " << cut;
  }
}

}  // namespace
}  // namespace utcell::storage
