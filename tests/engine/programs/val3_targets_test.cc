#include "engine/programs/val3_targets.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "engine/kinematics/staubli.h"
#include "engine/programs/val3_writer.h"

namespace utcell::programs {
namespace {

using kinematics::Joints;

struct Plan {
  kinematics::OpwModel model = kinematics::Rx160();
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  std::vector<Joints> q;
  std::map<std::string, std::string> files;

  // The writer's master application over `q`, with `edit` applied to the
  // data's text.
  explicit Plan(const std::string& edit_from = "",
                const std::string& edit_to = "") {
    X_FT.translation() = Eigen::Vector3d(80, 0, 650);
    X_FT.linear() = Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitY())
                        .toRotationMatrix();
    // Both elbow and both wrist signs, and a point behind the shoulder.
    for (int k = 0; k < 8; ++k) {
      Joints j;
      j << 0.1 + 0.05 * k, 0.3, (k % 2 ? -1 : 1) * 1.2, -0.5 + 0.1 * k,
          (k % 4 < 2 ? 1 : -1) * 0.6, 0.2 * k;
      q.push_back(j);
    }
    Joints back;
    back << 0.4, -1.6, 2.6, 0.3, 0.7, -0.2;
    q.push_back(back);
    Val3Application a;
    a.role = "master";
    a.model = "RX160";
    a.tool = Val3PoseOf(X_FT);
    a.points = q.size();
    a.runs = {
        {0, 1, -1}, {2, q.size() - 2, 0}, {q.size() - 1, q.size() - 1, -1}};
    std::string dtx;
    Val3DataWriter w(a, [&](std::string_view s) { dtx.append(s); });
    w.Begin();
    for (const Joints& j : q) {
      w.Point(Val3PoseOf(kinematics::ForwardKinematics(model, j) * X_FT),
              Val3ConfigOf(model, j));
    }
    w.End();
    if (!edit_from.empty()) {
      const std::size_t at = dtx.find(edit_from);
      EXPECT_NE(at, std::string::npos) << edit_from;
      dtx.replace(at, edit_from.size(), edit_to);
    }
    files = {{"master.pjx", Val3ProjectXml(a)},
             {"start.pgx", Val3StartXml(a)},
             {"stop.pgx", Val3StopXml(a)},
             {"scan.pgx", Val3ScanXml(a)},
             {"master.dtx", dtx}};
  }
  Val3ReadApplication Read() const {
    return ReadVal3Application(
        [this](const std::string& n) -> std::optional<std::string_view> {
          const auto it = files.find(n);
          if (it == files.end()) return std::nullopt;
          return std::string_view(it->second);
        },
        "master.pjx", "master/");
  }
};

TEST(Val3Targets, ThePointsOfTheWritersDataSolveToThePlannedJoints) {
  const Plan plan;
  ASSERT_TRUE(Val3ConfigOf(plan.model, plan.q.back()).righty);
  const Val3ReadApplication app = plan.Read();
  const Val3Path path = PathOf(app);
  const std::vector<Joints> q = JointTargets(plan.model, app, path);
  ASSERT_EQ(q.size(), plan.q.size() + 1);  // the movej to pScan[0] first
  EXPECT_LT((q[0] - plan.q[0]).norm(), 1e-7);
  for (std::size_t i = 0; i < plan.q.size(); ++i) {
    EXPECT_LT((q[i + 1] - plan.q[i]).cwiseAbs().maxCoeff(), 1e-7)
        << i << ": " << q[i + 1].transpose() << " / " << plan.q[i].transpose();
  }
}

TEST(Val3Targets, PointsInAFrameOfTheData) {
  // pScan in a frame 100 mm up the base's z: the frame added, the points
  // lowered by as much, the same joints.
  Plan plan(
      "    <Data name=\"pScan\"",
      "    <Data name=\"fUp\" access=\"public\" xsi:type=\"array\" "
      "type=\"frame\" size=\"1\">\n      <Value key=\"0\" x=\"0\" y=\"0\" "
      "z=\"100\" rx=\"0\" ry=\"0\" rz=\"0\" fatherId=\"world[0]\" />\n"
      "    </Data>\n    <Data name=\"pScan\"");
  std::string& dtx = plan.files["master.dtx"];
  // Each pScan value: z − 100, father fUp[0].
  const std::size_t begin = dtx.find("<Data name=\"pScan\"");
  std::string out = dtx.substr(0, begin);
  std::size_t pos = begin;
  for (;;) {
    const std::size_t z = dtx.find(" z=\"", pos);
    const std::size_t end = dtx.find("</Data>", pos);
    if (z == std::string::npos || z > end) break;
    const std::size_t q = dtx.find('"', z + 4);
    const double value = std::stod(dtx.substr(z + 4, q - z - 4));
    out += dtx.substr(pos, z + 4 - pos) + std::to_string(value - 100);
    pos = q;
  }
  out += dtx.substr(pos);
  std::size_t f = out.find("world[0]\" />", begin);
  while (f != std::string::npos) {
    out.replace(f, 8, "fUp[0]");
    f = out.find("world[0]\" />", f);
  }
  dtx = out;
  const Val3ReadApplication app = plan.Read();
  EXPECT_EQ(app.data.points.at("pScan").father, "fUp[0]");
  const std::vector<Joints> q = JointTargets(plan.model, app, PathOf(app));
  for (std::size_t i = 0; i < plan.q.size(); ++i)
    EXPECT_LT((q[i + 1] - plan.q[i]).cwiseAbs().maxCoeff(), 1e-6) << i;
}

TEST(Val3Targets, RefusalsNameThePointAndItsMove) {
  {
    Plan far("<Value key=\"4\" x=\"", "<Value key=\"4\" x=\"9");
    const Val3ReadApplication app = far.Read();
    try {
      JointTargets(far.model, app, PathOf(app));
      ADD_FAILURE();
    } catch (const Val3Error& e) {
      EXPECT_EQ(e.construct(), "pScan[4]");
      EXPECT_EQ(e.file(), "master/scan.pgx");
      EXPECT_GT(e.line(), 0);
      EXPECT_NE(std::string(e.what()).find("reach"), std::string::npos)
          << e.what();
    }
  }
  {
    Plan frame;
    std::string& dtx = frame.files["master.dtx"];
    std::size_t f = dtx.find("fatherId=\"world[0]\"");
    while (f != std::string::npos) {
      dtx.replace(f, 19, "fatherId=\"fNone[0]\"");
      f = dtx.find("fatherId=\"world[0]\"", f);
    }
    const Val3ReadApplication app = frame.Read();
    EXPECT_THROW(JointTargets(frame.model, app, PathOf(app)), Val3Error);
  }
}

}  // namespace
}  // namespace utcell::programs
