#include "storage/trajectory_writer.h"

#include <cassert>
#include <stdexcept>
#include <string>

namespace utcell::storage {

namespace {

constexpr cell::Robot kRobots[] = {cell::Robot::kMaster, cell::Robot::kSlave};
constexpr size_t kPoseBytes = 12 * sizeof(double);
constexpr size_t kJointBytes = 6 * sizeof(double);
// storage/trajectory_file.cc's layout: the magic, the header's size, the
// header, the point count; per point the line, (u, v) and the point frame; per
// point the positioner angle; per robot its base and tool poses, per point its
// joints, per point its tool in W.
constexpr size_t kPointBytes =
    sizeof(int32_t) + 2 * sizeof(double) + kPoseBytes;
static_assert(kPointBytes == kScanTrajectoryMaxPointBytes);
constexpr size_t kRobotFixedBytes = 2 * kPoseBytes;

// The JSON header of storage/trajectory_file.cc for a scan plan.
std::string TrajectoryHeader(const std::string& surface,
                             const cell::CellModel& cell,
                             const nlohmann::json& meta) {
  // A scan plan always carries the positioner angles and each robot's tool
  // poses, flagged for the decoder.
  nlohmann::json header = {
      {"surface", surface}, {"meta", meta}, {"positioner", true}};
  nlohmann::json robots = nlohmann::json::array();
  for (const cell::Robot r : kRobots) {
    const bool master = r == cell::Robot::kMaster;
    robots.push_back({{"role", master ? "master" : "slave"},
                      {"model", master ? cell.master.name : cell.slave.name},
                      {"tool_poses", true}});
  }
  header["robots"] = robots;
  return header.dump();
}

// Where each section of a trajectory of n points with a header of
// `head_bytes` starts.
struct Sections {
  Sections(size_t head_bytes, size_t n)
      : points(8 + 8 + head_bytes + 8),
        positioner(points + n * kPointBytes),
        robot{positioner + n * sizeof(double),
              positioner + n * sizeof(double) + kRobotFixedBytes +
                  n * (kJointBytes + kPoseBytes)},
        end(robot[1] + kRobotFixedBytes + n * (kJointBytes + kPoseBytes)) {}
  uint64_t joints(size_t r) const { return robot[r] + kRobotFixedBytes; }
  uint64_t tools(size_t r, size_t n) const {
    return joints(r) + n * kJointBytes;
  }
  uint64_t points;
  uint64_t positioner;
  uint64_t robot[2];
  uint64_t end;
};

template <typename T>
void Append(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

// storage/trajectory_file.cc's pose layout: the top 3 × 4 of the matrix, row by
// row.
void AppendPose(std::string& out, const Eigen::Isometry3d& X) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) Append(out, X.matrix()(i, j));
  }
}

}  // namespace

ScanTrajectoryEncoder::ScanTrajectoryEncoder(const std::string& surface,
                                             const cell::CellModel& cell,
                                             const nlohmann::json& meta,
                                             size_t points)
    : head_(TrajectoryHeader(surface, cell, meta)),
      n_(points),
      X_F_T_{cell.master_tool.X_FT, cell.slave_tool.X_FT} {}

uint64_t EstimateScanTrajectoryBytes(size_t points) {
  return Sections(4096, points).end;
}

uint64_t ScanTrajectoryEncoder::size() const {
  return Sections(head_.size(), n_).end;
}

void ScanTrajectoryEncoder::WriteFixed(const Sink& sink) const {
  const Sections at(head_.size(), n_);
  std::string bytes("UTTRJ001", 8);
  Append(bytes, static_cast<uint64_t>(head_.size()));
  bytes.append(head_);
  Append(bytes, static_cast<uint64_t>(n_));
  assert(bytes.size() == at.points);
  sink(0, bytes);
  for (size_t r = 0; r < 2; ++r) {
    // The base pose is not stored for scan plans (the positioner moves it in
    // W); the tool poses per point are.
    bytes.clear();
    AppendPose(bytes, Eigen::Isometry3d::Identity());
    AppendPose(bytes, X_F_T_[r]);
    sink(at.robot[r], bytes);
  }
}

void ScanTrajectoryEncoder::WriteBlock(const cell::DualTrajectory& header,
                                       size_t first,
                                       std::span<const cell::PairedPoint> block,
                                       const Sink& sink) {
  if (first > n_ || block.size() > n_ - first)
    throw std::out_of_range("trajectory points [" + std::to_string(first) +
                            ", " + std::to_string(first + block.size()) +
                            ") past its " + std::to_string(n_));
  const Sections at(head_.size(), n_);
  std::string& out = buffer_;
  out.clear();
  for (const cell::PairedPoint& pp : block) {
    Append(out, static_cast<int32_t>(pp.point.line));
    Append(out, pp.point.u_mm);
    Append(out, pp.point.v_mm);
    AppendPose(out, pp.point.X_WP);
  }
  sink(at.points + first * kPointBytes, out);
  out.clear();
  for (const cell::PairedPoint& pp : block) Append(out, pp.positioner_rad);
  sink(at.positioner + first * sizeof(double), out);
  for (size_t r = 0; r < 2; ++r) {
    const bool master = kRobots[r] == cell::Robot::kMaster;
    out.clear();
    for (const cell::PairedPoint& pp : block) {
      const kinematics::Joints& q = master ? pp.master.q : pp.slave.q;
      for (int j = 0; j < 6; ++j) Append(out, q[j]);
    }
    sink(at.joints(r) + first * kJointBytes, out);
    out.clear();
    for (const cell::PairedPoint& pp : block)
      AppendPose(out, cell::ToolInW(header, pp, kRobots[r]));
    sink(at.tools(r, n_) + first * kPoseBytes, out);
  }
}

}  // namespace utcell::storage
