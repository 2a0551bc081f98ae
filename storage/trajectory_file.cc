#include "storage/trajectory_file.h"

#include <cstring>
#include <span>
#include <stdexcept>

namespace utcell::storage {

namespace {
constexpr char kMagic[8] = {'U', 'T', 'T', 'R', 'J', '0', '0', '1'};

template <typename T>
void Put(std::string& out, const T& value) {
  out.append(reinterpret_cast<const char*>(&value), sizeof(T));
}

void PutPose(std::string& out, const Eigen::Isometry3d& X) {
  const Eigen::Matrix<double, 3, 4> m = X.matrix().topRows<3>();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 4; ++j) Put(out, m(i, j));
  }
}

class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}
  template <typename T>
  T Get() {
    if (pos_ + sizeof(T) > bytes_.size())
      throw std::runtime_error("trajectory truncated");
    T value;
    std::memcpy(&value, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return value;
  }
  std::string_view Take(size_t n) {
    if (pos_ + n > bytes_.size())
      throw std::runtime_error("trajectory truncated");
    auto s = bytes_.substr(pos_, n);
    pos_ += n;
    return s;
  }
  Eigen::Isometry3d Pose() {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 4; ++j) X.matrix()(i, j) = Get<double>();
    }
    return X;
  }
  size_t remaining() const { return bytes_.size() - pos_; }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};
}  // namespace

std::string EncodeTrajectory(const StoredTrajectory& t) {
  nlohmann::json header = {{"surface", t.surface}, {"meta", t.meta}};
  // The optional sections are flagged so that the decoder knows they are
  // there.
  if (!t.positioner_rad.empty()) header["positioner"] = true;
  nlohmann::json robots = nlohmann::json::array();
  for (const auto& r : t.robots) {
    nlohmann::json robot = {{"role", r.role}, {"model", r.model}};
    if (!r.X_W_tool.empty()) robot["tool_poses"] = true;
    robots.push_back(std::move(robot));
  }
  header["robots"] = robots;
  std::string head = header.dump();
  const uint64_t n = t.size();
  std::string out;
  out.reserve(64 + head.size() + n * (4 + 16 + 96 + t.robots.size() * 48) +
              t.robots.size() * 192);
  out.append(kMagic, sizeof kMagic);
  Put(out, static_cast<uint64_t>(head.size()));
  out += head;
  Put(out, n);
  for (uint64_t i = 0; i < n; ++i) {
    Put(out, t.line[i]);
    Put(out, t.u_mm[i]);
    Put(out, t.v_mm[i]);
    PutPose(out, t.X_W_point[i]);
  }
  if (!t.positioner_rad.empty()) {
    if (t.positioner_rad.size() != n)
      throw std::logic_error("positioner per point expected");
    for (double a : t.positioner_rad) Put(out, a);
  }
  for (const auto& r : t.robots) {
    PutPose(out, r.X_W_base);
    PutPose(out, r.X_flange_tool);
    if (r.joints_rad.size() != n)
      throw std::logic_error("joints per point expected");
    for (const auto& q : r.joints_rad) {
      for (double a : q) Put(out, a);
    }
    if (!r.X_W_tool.empty()) {
      if (r.X_W_tool.size() != n)
        throw std::logic_error("tool pose per point expected");
      for (const auto& X : r.X_W_tool) PutPose(out, X);
    }
  }
  return out;
}

TrajectoryLayout ReadTrajectoryLayout(std::uint64_t size,
                                      const TrajectoryBytes& read) {
  using L = TrajectoryLayout;
  const auto truncated = [] {
    return std::runtime_error("trajectory truncated");
  };
  const auto u64_at = [&](std::uint64_t offset) {
    if (offset > size || size - offset < 8) throw truncated();
    std::uint64_t v = 0;
    read(offset, std::as_writable_bytes(std::span(&v, 1)));
    return v;
  };
  if (size < sizeof kMagic) throw std::runtime_error("not a stored trajectory");
  char magic[sizeof kMagic];
  read(0, std::as_writable_bytes(std::span(magic)));
  if (std::memcmp(magic, kMagic, sizeof kMagic) != 0)
    throw std::runtime_error("not a stored trajectory");
  L layout;
  const std::uint64_t head_len = u64_at(sizeof kMagic);
  std::uint64_t at = sizeof kMagic + 8;
  if (head_len > size - at) throw truncated();
  std::string head(head_len, '\0');
  read(at, std::as_writable_bytes(std::span(head)));
  layout.header = nlohmann::json::parse(head);
  at += head_len;
  const std::uint64_t n = layout.points = u64_at(at);
  at += 8;
  // Each section must fit in what is left, checked before any product that
  // could overflow.
  const auto section = [&](std::uint64_t entry_bytes, std::uint64_t count) {
    if (count > (size - at) / entry_bytes) throw truncated();
    const std::uint64_t offset = at;
    at += count * entry_bytes;
    return offset;
  };
  layout.points_offset = section(L::kPointBytes, n);
  const nlohmann::json robots =
      layout.header.value("robots", nlohmann::json::array());
  bool positioner = layout.header.value("positioner", false);
  bool all_tool_poses = false;
  // Scan plans stored before the sections were flagged always carry the
  // positioner angles and every robot's tool poses: such a file is known by
  // its size.
  if (!layout.header.contains("positioner") && n > 0) {
    bool flagged = false;
    for (const auto& r : robots) flagged = flagged || r.contains("tool_poses");
    // What is left must be n · 8 + k · (2 poses + n · (joints + pose)),
    // compared without a product that could overflow.
    const std::uint64_t k = robots.size();
    const std::uint64_t remaining = size - at;
    if (!flagged && k <= remaining / (2 * L::kPoseBytes)) {
      const std::uint64_t rest = remaining - k * 2 * L::kPoseBytes;
      if (rest % n == 0 && rest / n == 8 + k * (L::kJointBytes + L::kPoseBytes))
        positioner = all_tool_poses = true;
    }
  }
  if (positioner) layout.positioner_offset = section(8, n);
  for (const auto& r : robots) {
    L::Robot robot;
    robot.role = r.value("role", "");
    robot.model = r.value("model", "");
    robot.fixed_poses_offset = section(L::kPoseBytes, 2);
    robot.joints_offset = section(L::kJointBytes, n);
    if (all_tool_poses || r.value("tool_poses", false))
      robot.tool_poses_offset = section(L::kPoseBytes, n);
    layout.robots.push_back(std::move(robot));
  }
  layout.end = at;
  return layout;
}

StoredTrajectory DecodeTrajectory(std::string_view bytes) {
  const auto read = [&](std::uint64_t offset, std::span<std::byte> out) {
    std::memcpy(out.data(), bytes.data() + offset, out.size());
  };
  const TrajectoryLayout layout = ReadTrajectoryLayout(bytes.size(), read);
  const uint64_t n = layout.points;
  StoredTrajectory t;
  t.surface = layout.header.value("surface", "");
  t.meta = layout.header.value("meta", nlohmann::json::object());
  Reader in(bytes.substr(layout.points_offset));
  t.line.resize(n);
  t.u_mm.resize(n);
  t.v_mm.resize(n);
  t.X_W_point.resize(n);
  for (uint64_t i = 0; i < n; ++i) {
    t.line[i] = in.Get<int32_t>();
    t.u_mm[i] = in.Get<double>();
    t.v_mm[i] = in.Get<double>();
    t.X_W_point[i] = in.Pose();
  }
  if (layout.positioner_offset) {
    Reader angles(bytes.substr(*layout.positioner_offset));
    t.positioner_rad.resize(n);
    for (double& a : t.positioner_rad) a = angles.Get<double>();
  }
  for (const TrajectoryLayout::Robot& r : layout.robots) {
    StoredTrajectory::Robot robot;
    robot.role = r.role;
    robot.model = r.model;
    Reader poses(bytes.substr(r.fixed_poses_offset));
    robot.X_W_base = poses.Pose();
    robot.X_flange_tool = poses.Pose();
    Reader joints(bytes.substr(r.joints_offset));
    robot.joints_rad.resize(n);
    for (auto& q : robot.joints_rad) {
      for (double& a : q) a = joints.Get<double>();
    }
    if (r.tool_poses_offset) {
      Reader tools(bytes.substr(*r.tool_poses_offset));
      robot.X_W_tool.resize(n);
      for (auto& X : robot.X_W_tool) X = tools.Pose();
    }
    t.robots.push_back(std::move(robot));
  }
  return t;
}

}  // namespace utcell::storage
