#include "engine/programs/val3_targets.h"

#include <cmath>
#include <numbers>
#include <string>

#include "engine/programs/val3_writer.h"

namespace utcell::programs {
namespace {

constexpr double kRadPerDeg = std::numbers::pi / 180.0;

std::string ConfigName(const Val3Config& c) {
  return std::string(c.righty ? "righty" : "lefty") + "/" +
         (c.enegative ? "enegative" : "epositive") + "/" +
         (c.wnegative ? "wnegative" : "wpositive");
}

// A father "name[i]" of the data as a pose in the base.
Eigen::Isometry3d FatherInBase(const Val3ReadApplication& app,
                               const std::string& father, const Val3Step& step,
                               const std::string& what, int depth = 0) {
  if (father == "world[0]") return Eigen::Isometry3d::Identity();
  const std::size_t open = father.find('[');
  const std::string name = father.substr(0, open);
  const auto it = app.data.frames.find(name);
  std::size_t index = 0;
  bool ok = it != app.data.frames.end() && depth < 4;
  if (ok) {
    const std::string digits =
        father.substr(open + 1, father.size() - open - 2);
    ok = !digits.empty() && digits.size() < 9 &&
         digits.find_first_not_of("0123456789") == std::string::npos;
    if (ok) index = std::stoul(digits);
    ok = ok && index < it->second.size();
  }
  if (!ok) {
    throw Val3Error(app.files[step.file], static_cast<int>(step.line), what,
                    what + "'s father " + father +
                        " is neither world[0] nor a frame of the data");
  }
  const Val3Frame& f = it->second[index];
  return FatherInBase(app, f.father, step, what, depth + 1) *
         IsometryOf(f.pose);
}

}  // namespace

std::vector<kinematics::Joints> JointTargets(const kinematics::OpwModel& model,
                                             const Val3ReadApplication& app,
                                             const Val3Path& path) {
  std::vector<kinematics::Joints> out;
  out.reserve(path.moves.size());
  kinematics::Joints prev = kinematics::Joints::Zero();
  kinematics::IkSolutions ik;
  for (const Val3Step* s : path.moves) {
    const std::string file = app.files[s->file];
    const int line = static_cast<int>(s->line);
    const std::string what =
        std::string(s->array) + "[" + std::to_string(s->index) + "]";
    kinematics::Joints q;
    if (s->joint_target) {
      const auto& j = app.data.joints.at(std::string(s->array))[s->index];
      for (int k = 0; k < 6; ++k) q[k] = j[k] * kRadPerDeg;
      if (!kinematics::WithinLimits(model, q)) {
        throw Val3Error(file, line, what,
                        what + " is outside " + model.name + "'s joint limits");
      }
    } else {
      const Val3PointArray& array = app.data.points.at(std::string(s->array));
      const Val3PointRx& p = array.points[s->index];
      const Val3Frame& tool =
          app.data.tools.at(std::string(s->tool))[s->tool_index];
      if (tool.father != "flange[0]") {
        throw Val3Error(file, line, std::string(s->tool),
                        "the tool " + std::string(s->tool) + "'s father " +
                            tool.father + " is not flange[0]");
      }
      const Eigen::Isometry3d X_BT =
          FatherInBase(app, array.father, *s, what) * IsometryOf(p.pose);
      const Eigen::Isometry3d X_BF = X_BT * IsometryOf(tool.pose).inverse();
      kinematics::InverseKinematics(model, X_BF, &ik, prev);
      bool found = false;
      double best = 0;
      std::string others;
      for (const kinematics::IkSolution& b : ik.branch) {
        if (!b.valid()) continue;
        kinematics::Joints cand = b.q;
        if (!kinematics::WrapIntoLimits(model, prev, &cand)) continue;
        const Val3Config c = Val3ConfigOf(model, cand);
        if (!(c == p.config)) {
          if (others.find(ConfigName(c)) == std::string::npos)
            others += (others.empty() ? "" : ", ") + ConfigName(c);
          continue;
        }
        const double d = (cand - prev).squaredNorm();
        if (!found || d < best) {
          q = cand;
          best = d;
          found = true;
        }
      }
      if (!found) {
        throw Val3Error(
            file, line, what,
            others.empty()
                ? what + " is out of " + model.name +
                      "'s reach or outside its joint limits"
                : what + " has no solution with its configuration " +
                      ConfigName(p.config) + " within " + model.name +
                      "'s limits (it has with " + others + ")");
      }
    }
    out.push_back(q);
    prev = q;
  }
  return out;
}

}  // namespace utcell::programs
