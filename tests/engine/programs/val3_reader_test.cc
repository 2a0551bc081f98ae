#include "engine/programs/val3_reader.h"

#include <gtest/gtest.h>

#include <map>
#include <string>

#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "engine/programs/val3_writer.h"

namespace utcell::programs {
namespace {

using Kind = Val3Step::Kind;

// A VAL3 project written by hand, the way an SRS user or an offline
// programming tool lays one out (not the writer's text): single quotes,
// attributes in another order, a frame, a jointRx, a num array, a program
// called from start, if/else, a for with a step, a while, comments.
const std::map<std::string, std::string> kHandProject = {
    {"cell.pjx",
     "<?xml version='1.0' encoding='utf-8'?>\n"
     "<Project xmlns='http://www.staubli.com/robotics/VAL3/Project/3'>\n"
     "  <Parameters version='s7.11' stackSize='5000' "
     "millimeterUnit='true'/>\n"
     "  <Programs>\n"
     "    <Program file='start.pgx'/>\n"
     "    <Program file='sweep.pgx'/>\n"
     "  </Programs>\n"
     "  <Database><Data file='cell.dtx'/></Database>\n"
     "  <Libraries/>\n"
     "</Project>\n"},
    {"cell.dtx",
     "<?xml version='1.0' encoding='utf-8'?>\n"
     "<Database xmlns='http://www.staubli.com/robotics/VAL3/Data/2' "
     "xmlns:xsi='http://www.w3.org/2001/XMLSchema-instance'>\n"
     " <Datas>\n"
     "  <Data name='jHome' access='private' xsi:type='array' type='jointRx' "
     "size='1'>\n"
     "   <Value key='0' j1='0' j2='-30' j3='120' j4='0' j5='-45' j6='0'/>\n"
     "  </Data>\n"
     "  <Data name='tUT' access='public' xsi:type='array' type='tool' "
     "size='1'>\n"
     "   <Value key='0' fatherId='flange[0]' x='0' y='0' z='250' rx='0' "
     "ry='90' rz='0' ioLink='valve1'/>\n"
     "  </Data>\n"
     "  <Data name='fPart' access='public' xsi:type='array' type='frame' "
     "size='1'>\n"
     "   <Value key='0' x='800' y='0' z='200' rx='0' ry='0' rz='0' "
     "fatherId='world[0]'/>\n"
     "  </Data>\n"
     "  <Data name='mFast' xsi:type='array' type='mdesc' size='1'>\n"
     "   <Value key='0' accel='50' vel='50' decel='50' tvel='200' "
     "rvel='45' blend='off' leave='0' reach='0'/>\n"
     "  </Data>\n"
     "  <Data name='mSweep' xsi:type='array' type='mdesc' size='1'>\n"
     "   <Value key='0' accel='100' vel='100' decel='100' tvel='25.5' "
     "rvel='30' blend='Cartesian' leave='0.5' reach='0.5'/>\n"
     "  </Data>\n"
     "  <Data name='dGate' xsi:type='array' type='dio' size='1'>\n"
     "   <Value key='0' link='Board-1\\%Q3'/>\n"
     "  </Data>\n"
     "  <Data name='dGo' xsi:type='array' type='dio' size='1'>\n"
     "   <Value key='0' link='Board-1\\%I2'/>\n"
     "  </Data>\n"
     "  <Data name='nPasses' xsi:type='array' type='num' size='1'>\n"
     "   <Value key='0' value='2'/>\n"
     "  </Data>\n"
     "  <!-- the four corners of the sweep, keys out of order -->\n"
     "  <Data name='pC' xsi:type='array' type='pointRx' size='4'>\n"
     "   <Value key='1' x='100' y='0' z='0' rx='180' ry='0' rz='0' "
     "shoulder='lefty' elbow='epositive' wrist='wpositive' "
     "fatherId='fPart[0]'/>\n"
     "   <Value key='0' x='0' y='0' z='0' rx='180' ry='0' rz='0' "
     "shoulder='lefty' elbow='epositive' wrist='wpositive' "
     "fatherId='fPart[0]'/>\n"
     "   <Value key='2' x='100' y='10' z='0' rx='180' ry='0' rz='0' "
     "shoulder='lefty' elbow='epositive' wrist='wnegative' "
     "fatherId='fPart[0]'/>\n"
     "   <Value key='3' x='0' y='10' z='0' rx='180' ry='0' rz='0' "
     "shoulder='righty' elbow='enegative' wrist='wpositive' "
     "fatherId='fPart[0]'/>\n"
     "  </Data>\n"
     " </Datas>\n"
     "</Database>\n"},
    {"start.pgx",
     "<?xml version='1.0' encoding='utf-8'?>\n"
     "<Programs xmlns='http://www.staubli.com/robotics/VAL3/Program/2' "
     "xmlns:xsi='http://www.w3.org/2001/XMLSchema-instance'>\n"
     "  <Program name='start' access='public'>\n"
     "    <Locals>\n"
     "      <Local name='k' type='num' xsi:type='array' size='1'/>\n"
     "    </Locals>\n"
     "    <Code><![CDATA[begin\n"     // line 7
     "  // home, then the passes\n"   // 8
     "  movej(jHome, tUT, mFast)\n"   // 9
     "  waitEndMove()\n"              // 10
     "  wait(dGo == true)\n"          // 11
     "  for k = 1 to nPasses\n"       // 12
     "    call sweep()\n"             // 13
     "  endFor\n"                     // 14
     "  putln(\"done // really\")\n"  // 15
     "end\n"
     "]]></Code>\n"
     "  </Program>\n"
     "</Programs>\n"},
    {"sweep.pgx",
     "<?xml version='1.0' encoding='utf-8'?>\n"
     "<Programs xmlns='http://www.staubli.com/robotics/VAL3/Program/2' "
     "xmlns:xsi='http://www.w3.org/2001/XMLSchema-instance'>\n"
     "  <Program name='sweep' access='private'>\n"
     "    <Locals>\n"
     "      <Local name='i' type='num' xsi:type='array' size='1'/>\n"
     "      <Local name='bUp' type='bool' xsi:type='array' size='1'/>\n"
     "    </Locals>\n"
     "    <Code>\n"
     "<![CDATA[begin\n"                       // line 9
     "  movel(pC[0], tUT, mSweep)\n"          // 10
     "  waitEndMove()\n"                      // 11
     "  dGate = true\n"                       // 12
     "  for i = 1 to size(pC) - 1 step 2\n"   // 13
     "    movel(pC[i], tUT, mSweep)\n"        // 14
     "    if (i + 1) < size(pC) and !bUp\n"   // 15
     "      movel(pC[i + 1], tUT, mSweep)\n"  // 16
     "    else\n"                             // 17
     "      bUp = true\n"                     // 18
     "    endIf\n"                            // 19
     "  endFor\n"                             // 20
     "  i = 0\n"                              // 21
     "  while i < 1\n"                        // 22
     "    i = i + 0.5\n"                      // 23
     "  endWhile\n"                           // 24
     "  waitEndMove()\n"                      // 25
     "  dGate = false\n"                      // 26
     "end\n"
     "]]></Code>\n"
     "  </Program>\n"
     "</Programs>\n"},
};

Val3FileSource Files(const std::map<std::string, std::string>& files) {
  return [&files](const std::string& name) -> std::optional<std::string_view> {
    const auto it = files.find(name);
    if (it == files.end()) return std::nullopt;
    return std::string_view(it->second);
  };
}

TEST(Val3Reader, ReadsAProjectWrittenByHand) {
  const Val3ReadApplication app =
      ReadVal3Application(Files(kHandProject), "cell.pjx", "robot/");
  EXPECT_EQ(app.name, "cell");
  const Val3PointArray& pc = app.data.points.at("pC");
  ASSERT_EQ(pc.points.size(), 4u);
  EXPECT_EQ(pc.father, "fPart[0]");
  EXPECT_DOUBLE_EQ(pc.points[1].pose.x_mm, 100);
  EXPECT_DOUBLE_EQ(pc.points[0].pose.rx_deg, 180);
  EXPECT_TRUE(pc.points[2].config.wnegative);
  EXPECT_TRUE(pc.points[3].config.righty);
  EXPECT_TRUE(pc.points[3].config.enegative);
  EXPECT_FALSE(pc.points[0].config.righty);
  EXPECT_DOUBLE_EQ(app.data.joints.at("jHome")[0][2], 120);
  EXPECT_EQ(app.data.tools.at("tUT")[0].father, "flange[0]");
  EXPECT_DOUBLE_EQ(app.data.tools.at("tUT")[0].pose.ry_deg, 90);
  EXPECT_DOUBLE_EQ(app.data.frames.at("fPart")[0].pose.x_mm, 800);
  EXPECT_DOUBLE_EQ(app.data.mdescs.at("mSweep")[0].tvel_mm_per_s, 25.5);
  EXPECT_EQ(app.data.mdescs.at("mFast")[0].blend, "off");
  EXPECT_TRUE(app.data.dios.at("dGo")[0].input);
  EXPECT_FALSE(app.data.dios.at("dGate")[0].input);

  // The run: home, wait for dGo, then two passes of the sweep (pC 0, 1, 2,
  // 3 on the first; on the second bUp is still false, a local of a new
  // call: the same).
  std::string trace;
  for (const Val3Step& s : app.steps) {
    switch (s.kind) {
      case Kind::kMoveJ:
        trace += "J" + std::string(s.array) + std::to_string(s.index) + " ";
        break;
      case Kind::kMoveL:
        trace += "L" + std::to_string(s.index) + " ";
        break;
      case Kind::kWaitEndMove:
        trace += "W ";
        break;
      case Kind::kSetDio:
        trace += std::string(s.dio) + (s.value ? "+ " : "- ");
        break;
      case Kind::kWaitDio:
        trace += "?" + std::string(s.dio) + (s.value ? "+ " : "- ");
        break;
    }
  }
  EXPECT_EQ(trace,
            "JjHome0 W ?dGo+ "
            "L0 W dGate+ L1 L2 L3 W dGate- "
            "L0 W dGate+ L1 L2 L3 W dGate- ");
  EXPECT_EQ(app.steps[0].line, 9u);
  EXPECT_EQ(app.Where(app.steps[0]), "robot/start.pgx:9");
  EXPECT_EQ(app.Where(app.steps[3]), "robot/sweep.pgx:10");
  EXPECT_EQ(app.Where(app.steps[7]), "robot/sweep.pgx:16");
  EXPECT_EQ(app.steps[3].mdesc, "mSweep");
  EXPECT_EQ(app.steps[3].tool, "tUT");
}

// The writer's applications read back: the points to the last digit the
// writer prints, each the target of exactly one move in order, the line
// handshake and the master's gate.
TEST(Val3Reader, ReadsEverythingTheWriterWrites) {
  const kinematics::OpwModel model = kinematics::Rx160();
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  X_FT.translation() = Eigen::Vector3d(80, 0, 650);
  const int lines[] = {-1, -1, 0, 0, 0, 0, -1, 1, 1, 1, -1, 2, 2, -1};
  const std::size_t n = std::size(lines);
  for (const char* role : {"master", "slave"}) {
    for (bool positioner : {false, true}) {
      Val3Application a;
      a.role = role;
      a.model = "RX160";
      a.job_id = "job";
      a.part = "part";
      a.cell = "cell";
      a.tool = Val3PoseOf(X_FT);
      a.points = n;
      a.positioner = positioner;
      a.scan.tvel_mm_per_s = 37.5;
      for (std::size_t i = 0; i < n; ++i) {
        if (a.runs.empty() || a.runs.back().line != lines[i]) {
          a.runs.push_back({i, i, lines[i]});
        } else {
          a.runs.back().last = i;
        }
      }
      std::vector<Val3Pose> poses;
      std::vector<Val3Config> configs;
      std::string dtx;
      Val3DataWriter w(a, [&](std::string_view s) { dtx.append(s); });
      w.Begin();
      for (std::size_t i = 0; i < n; ++i) {
        kinematics::Joints q;
        q << 0.1 + 0.02 * i, 0.3, (i % 3 == 0 ? -1 : 1) * 1.2, -0.5,
            (i % 2 ? -1 : 1) * 0.6, 0.2;
        poses.push_back(
            Val3PoseOf(kinematics::ForwardKinematics(model, q) * X_FT));
        configs.push_back(Val3ConfigOf(model, q));
        w.Point(poses.back(), configs.back());
      }
      if (w.has_axis()) {
        for (std::size_t i = 0; i < n; ++i) w.Axis(0.5 * i);
      }
      w.End();
      const std::map<std::string, std::string> files = {
          {std::string(role) + ".pjx", Val3ProjectXml(a)},
          {"start.pgx", Val3StartXml(a)},
          {"stop.pgx", Val3StopXml(a)},
          {"scan.pgx", Val3ScanXml(a)},
          {std::string(role) + ".dtx", dtx}};
      const Val3ReadApplication app = ReadVal3Application(
          Files(files), std::string(role) + ".pjx", std::string(role) + "/");
      const Val3PointArray& p = app.data.points.at("pScan");
      ASSERT_EQ(p.points.size(), n);
      EXPECT_EQ(p.father, "world[0]");
      for (std::size_t i = 0; i < n; ++i) {
        EXPECT_NEAR(p.points[i].pose.x_mm, poses[i].x_mm, 1e-8);  // %.12g
        EXPECT_NEAR(p.points[i].pose.rz_deg, poses[i].rz_deg, 1e-8);
        EXPECT_EQ(p.points[i].config, configs[i]) << i;
      }
      EXPECT_NEAR(app.data.mdescs.at("mScan")[0].tvel_mm_per_s, 37.5, 0);
      EXPECT_EQ(app.data.nums.count("nPositionerDeg"),
                positioner && std::string(role) == "master" ? 1u : 0u);
      // movej to 0, then every point once, in order, by movel.
      std::vector<std::uint32_t> targets;
      int waits_high = 0, gate_high = 0, moves_gated = 0;
      bool gate = false;
      for (const Val3Step& s : app.steps) {
        if (s.kind == Kind::kMoveJ) {
          EXPECT_TRUE(targets.empty());
          EXPECT_EQ(s.index, 0u);
          EXPECT_EQ(s.mdesc, "mApproach");
        }
        if (s.kind == Kind::kMoveL) {
          targets.push_back(s.index);
          if (gate) ++moves_gated;
        }
        if (s.kind == Kind::kWaitDio && s.value) ++waits_high;
        if (s.kind == Kind::kSetDio && s.dio == "dLineStart") {
          gate = s.value;
          if (s.value) ++gate_high;
        }
      }
      ASSERT_EQ(targets.size(), n);
      for (std::size_t i = 0; i < n; ++i) EXPECT_EQ(targets[i], i);
      EXPECT_EQ(waits_high, 3);  // three lines
      if (std::string(role) == "master") {
        EXPECT_EQ(gate_high, 3);
        EXPECT_EQ(moves_gated, 3 + 2 + 1);  // a line's further points
      } else {
        EXPECT_EQ(gate_high, 0);
      }
    }
  }
}

// What the reader refuses, each with its file, line and construct.
struct Refusal {
  std::string file, text;
  std::string where, construct;
};

void ExpectRefused(std::map<std::string, std::string> files, const Refusal& r,
                   const Val3Limits& limits = {}) {
  if (!r.file.empty()) files[r.file] = r.text;
  try {
    ReadVal3Application(Files(files), "cell.pjx", "m/", limits);
    ADD_FAILURE() << "accepted: " << r.where << " " << r.construct;
  } catch (const Val3Error& e) {
    EXPECT_EQ(e.file() + ":" + std::to_string(e.line()), r.where) << e.what();
    EXPECT_NE(e.construct().find(r.construct), std::string::npos)
        << e.construct() << " / " << e.what();
    EXPECT_NE(std::string(e.what()).find(r.where), std::string::npos);
  }
}

std::string Replace(std::string s, const std::string& from,
                    const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(Val3Reader, RefusesUnknownStatementsNamingFileLineAndConstruct) {
  const std::string sweep = kHandProject.at("sweep.pgx");
  ExpectRefused(kHandProject,
                {"sweep.pgx", Replace(sweep, "  i = 0\n", "  delay(0.5)\n"),
                 "m/sweep.pgx:21", "delay"});
  ExpectRefused(kHandProject,
                {"sweep.pgx", Replace(sweep, "  i = 0\n", "  x = sin(3)\n"),
                 "m/sweep.pgx:21", "x"});
  ExpectRefused(kHandProject,
                {"sweep.pgx", Replace(sweep, "  i = 0\n", "  i = sin(3)\n"),
                 "m/sweep.pgx:21", "sin()"});
  ExpectRefused(kHandProject, {"sweep.pgx",
                               Replace(sweep, "movel(pC[0], tUT, mSweep)",
                                       "movec(pC[0], pC[1], tUT, mSweep)"),
                               "m/sweep.pgx:10", "movec"});
  ExpectRefused(kHandProject, {"sweep.pgx", Replace(sweep, "    endIf\n", ""),
                               "m/sweep.pgx:19", "endFor"});
  // A statement never executed is refused all the same.
  ExpectRefused(
      kHandProject,
      {"sweep.pgx", Replace(sweep, "      bUp = true\n", "      taskCreate\n"),
       "m/sweep.pgx:18", "taskCreate"});
  ExpectRefused(kHandProject, {"start.pgx",
                               Replace(kHandProject.at("start.pgx"),
                                       "call sweep()", "call other()"),
                               "m/start.pgx:13", "other"});
}

TEST(Val3Reader, RefusesRunsOutsideTheData) {
  const std::string sweep = kHandProject.at("sweep.pgx");
  ExpectRefused(kHandProject, {"sweep.pgx",
                               Replace(sweep, "movel(pC[0], tUT, mSweep)",
                                       "movel(pC[4], tUT, mSweep)"),
                               "m/sweep.pgx:10", "pC"});
  ExpectRefused(
      kHandProject,
      {"sweep.pgx", Replace(sweep, "    i = i + 0.5\n", "    dGate = false\n"),
       "m/sweep.pgx:22", "loop"},
      {.max_steps = 10'000});
  ExpectRefused(kHandProject,
                {"sweep.pgx", Replace(sweep, "dGate = true", "dGo = true"),
                 "m/sweep.pgx:12", "dGo"});
  ExpectRefused(
      kHandProject,
      {"sweep.pgx", Replace(sweep, "  dGate = true\n", "  if dGo\n  endIf\n"),
       "m/sweep.pgx:12", "dGo"});
}

TEST(Val3Reader, RefusesBadXmlAndDataOutsideTheSubset) {
  const std::string dtx = kHandProject.at("cell.dtx");
  ExpectRefused(kHandProject,
                {"cell.dtx", Replace(dtx, "  </Data>\n </Datas>", " </Datas>"),
                 "m/cell.dtx:34", "</Datas>"});
  ExpectRefused(kHandProject,
                {"cell.dtx",
                 Replace(dtx, "<?xml version='1.0' encoding='utf-8'?>\n",
                         "<?xml version='1.0'?>\n<!DOCTYPE d [<!ENTITY a "
                         "'aaaa'>]>\n"),
                 "m/cell.dtx:2", "DOCTYPE"});
  ExpectRefused(kHandProject, {"cell.dtx",
                               Replace(dtx, "type='pointRx' size='4'",
                                       "type='pointRx' size='99999999999'"),
                               "m/cell.dtx:29", "size"});
  ExpectRefused(kHandProject, {"cell.dtx",
                               Replace(dtx, "type='pointRx' size='4'",
                                       "type='pointRx' size='5'"),
                               "m/cell.dtx:29", "pC"});
  ExpectRefused(kHandProject, {"cell.dtx",
                               Replace(dtx, "<Value key='0' value='2'/>",
                                       "<Value key='0' value='2x'/>"),
                               "m/cell.dtx:26", "value"});
  ExpectRefused(kHandProject,
                {"cell.dtx", Replace(dtx, "type='num'", "type='aio'"),
                 "m/cell.dtx:25", "aio"});
  ExpectRefused(
      kHandProject,
      {"cell.dtx", Replace(dtx, "shoulder='righty'", "shoulder='sideways'"),
       "m/cell.dtx:33", "shoulder"});
  ExpectRefused(kHandProject, {"cell.dtx",
                               Replace(dtx, "fatherId='world[0]'/>",
                                       "fatherId='world[0]' forearm='x'/>"),
                               "m/cell.dtx:11", "forearm"});
  ExpectRefused(
      kHandProject,
      {"cell.dtx", dtx.substr(0, dtx.size() / 2),
       "m/cell.dtx:" +
           std::to_string(
               1 + std::count(dtx.begin(), dtx.begin() + dtx.size() / 2, '\n')),
       ""});
  ExpectRefused(kHandProject,
                {"cell.pjx",
                 Replace(kHandProject.at("cell.pjx"), "<Libraries/>",
                         "<Libraries><Library alias='x' path='y'/>"
                         "</Libraries>"),
                 "m/cell.pjx:9", "Library"});
  ExpectRefused(kHandProject,
                {"cell.pjx",
                 Replace(kHandProject.at("cell.pjx"), "file='sweep.pgx'",
                         "file='../sweep.pgx'"),
                 "m/cell.pjx:6", "file"});
  std::map<std::string, std::string> missing = kHandProject;
  missing.erase("sweep.pgx");
  ExpectRefused(missing, {"", "", "m/cell.pjx:6", "sweep.pgx"});
  missing = kHandProject;
  missing.erase("cell.pjx");
  ExpectRefused(missing, {"", "", "m/cell.pjx:0", "file"});
  // The values of all arrays, bounded.
  ExpectRefused(kHandProject, {"", "", "m/cell.dtx:29", "size"},
                {.max_values = 8});
}

TEST(Val3Reader, DataAloneAndEntities) {
  const Val3Data d = ReadVal3Data(
      "<Database xmlns=\"http://www.staubli.com/robotics/VAL3/Data/2\">"
      "<Datas><Data name=\"dX\" type=\"dio\" size=\"1\">"
      "<Value key=\"0\" link=\"A&amp;B\\%Q&#49;\"/></Data></Datas>"
      "</Database>",
      "x.dtx");
  EXPECT_EQ(d.dios.at("dX")[0].link, "A&B\\%Q1");
  EXPECT_THROW(ReadVal3Data("<Database><Datas></Datas></Database><x/>", "x"),
               Val3Error);
  EXPECT_THROW(
      ReadVal3Data("<Database><Datas a='1' a='2'></Datas></Database>", "x"),
      Val3Error);
  EXPECT_THROW(ReadVal3Data("", "x"), Val3Error);
}

}  // namespace
}  // namespace utcell::programs
