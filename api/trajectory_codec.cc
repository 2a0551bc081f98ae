#include "api/trajectory_codec.h"

#include <cstring>
#include <stdexcept>

namespace utcell::api {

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

StoredTrajectory DecodeTrajectory(std::string_view bytes) {
  Reader in(bytes);
  if (in.Take(sizeof kMagic) != std::string_view(kMagic, sizeof kMagic)) {
    throw std::runtime_error("not a stored trajectory");
  }
  auto head_len = in.Get<uint64_t>();
  auto header = nlohmann::json::parse(in.Take(head_len));
  StoredTrajectory t;
  t.surface = header.value("surface", "");
  t.meta = header.value("meta", nlohmann::json::object());
  const uint64_t n = in.Get<uint64_t>();
  if (n > in.remaining() / (4 + 16 + 96))
    throw std::runtime_error("trajectory truncated");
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
  const nlohmann::json robots = header.value("robots", nlohmann::json::array());
  bool positioner = header.value("positioner", false);
  bool all_tool_poses = false;
  // Scan plans stored before the sections were flagged always carry the
  // positioner angles and every robot's tool poses: such a file is known by
  // its size.
  if (!header.contains("positioner") && n > 0) {
    bool flagged = false;
    for (const auto& r : robots) flagged = flagged || r.contains("tool_poses");
    const uint64_t k = robots.size();
    const uint64_t full = n * 8 + k * (2 * 96 + n * (48 + 96));
    if (!flagged && in.remaining() == full) positioner = all_tool_poses = true;
  }
  if (positioner) {
    if (n > in.remaining() / 8)
      throw std::runtime_error("trajectory truncated");
    t.positioner_rad.resize(n);
    for (double& a : t.positioner_rad) a = in.Get<double>();
  }
  for (const auto& r : robots) {
    StoredTrajectory::Robot robot;
    robot.role = r.value("role", "");
    robot.model = r.value("model", "");
    robot.X_W_base = in.Pose();
    robot.X_flange_tool = in.Pose();
    if (n > in.remaining() / 48)
      throw std::runtime_error("trajectory truncated");
    robot.joints_rad.resize(n);
    for (auto& q : robot.joints_rad) {
      for (double& a : q) a = in.Get<double>();
    }
    if (all_tool_poses || r.value("tool_poses", false)) {
      if (n > in.remaining() / 96)
        throw std::runtime_error("trajectory truncated");
      robot.X_W_tool.resize(n);
      for (auto& X : robot.X_W_tool) X = in.Pose();
    }
    t.robots.push_back(std::move(robot));
  }
  return t;
}

}  // namespace utcell::api
