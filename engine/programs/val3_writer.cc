#include "engine/programs/val3_writer.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "engine/core/errors.h"
#include "engine/geometry/euler.h"

// The format facts this writer relies on (what SRS-generated applications
// and the offline programming tools that write them, RoboDK's and Delmia's
// Stäubli translators, have in common; the VAL3 reference manual for the
// instructions):
// - An application is a folder holding <name>.pjx, its programs (one .pgx a
//   program) and its data (<name>.dtx). The project is
//   <Project xmlns="http://www.staubli.com/robotics/VAL3/Project/3"> with
//   <Parameters version="s7…" stackSize millimeterUnit="true"/>,
//   <Programs><Program file="start.pgx"/>…</Programs>,
//   <Database><Data file="<name>.dtx"/></Database> and <Libraries/>.
// - A .pgx is <Programs xmlns="http://www.staubli.com/robotics/VAL3/Program/2">
//   holding <Program name=… access=…> with <Locals> (each
//   <Local name type xsi:type="array" size/>) and the code in
//   <Code><![CDATA[begin … end]]></Code>. `start` runs when the application
//   starts, `stop` when it stops; `//` begins a comment.
// - A .dtx is <Database xmlns="http://www.staubli.com/robotics/VAL3/Data/2">
//   <Datas> of <Data name access xsi:type="array" type size> each holding
//   <Value key="i" …/> per element. A pointRx value carries x y z (mm) rx ry
//   rz (deg), shoulder (lefty/righty), elbow (epositive/enegative), wrist
//   (wpositive/wnegative) and fatherId="world[0]" (the frame it is in); a
//   tool the same pose with fatherId="flange[0]"; an mdesc accel vel decel
//   (% of nominal) tvel (mm/s) rvel (deg/s) blend (off/joint/Cartesian)
//   leave reach (mm); a dio link="<board>\%Q<n>" (outputs) or %I<n> (inputs);
//   a num value="…".
// - movej(point, tool, mdesc) reaches a point in joint interpolation (it may
//   change configuration, the point's config says to which); movel moves the
//   TCP on a straight line and keeps the configuration. Both only queue the
//   motion and return at once: the interpreter runs ahead of the arm (the
//   blend needs the next motion), so a dio written after a movel changes
//   when the interpreter gets there, not when the arm does. waitEndMove()
//   waits until the queued motions have ended and the arm has settled, which
//   is what makes a dio change happen where the arm is. Writing a dio of type
//   output sets the output; wait(condition) blocks until it holds.
// - rx, ry, rz are X-Y-Z Euler angles: R = Rx(rx)·Ry(ry)·Rz(rz), seed 000
//   Eq. 15.

namespace utcell::programs {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string Num(double v) {
  if (v == 0.0) v = 0.0;  // no "-0"
  char buf[32];
  const int n = std::snprintf(buf, sizeof buf, "%.12g", v);
  return std::string(buf, static_cast<std::size_t>(n));
}

// User text (part names) inside XML comments and CDATA `//` comments: only
// characters that end neither ("--", "]]>", a newline).
std::string Safe(std::string_view s) {
  std::string out;
  for (char c : s) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') ||
                    (c >= '0' && c <= '9') || c == ' ' || c == '_' ||
                    c == '.' || c == ':' || c == '/' || c == '(' || c == ')' ||
                    c == ',' || c == '=' || c == '+';
    out += ok ? c : '_';
    if (out.size() >= 120) break;
  }
  return out;
}

std::string PoseAttributes(const Val3Pose& p) {
  return "x=\"" + Num(p.x_mm) + "\" y=\"" + Num(p.y_mm) + "\" z=\"" +
         Num(p.z_mm) + "\" rx=\"" + Num(p.rx_deg) + "\" ry=\"" + Num(p.ry_deg) +
         "\" rz=\"" + Num(p.rz_deg) + "\"";
}

std::string MdescValue(const Val3Mdesc& m) {
  return "      <Value key=\"0\" accel=\"" + Num(m.accel_pct) + "\" vel=\"" +
         Num(m.vel_pct) + "\" decel=\"" + Num(m.decel_pct) + "\" tvel=\"" +
         Num(m.tvel_mm_per_s) + "\" rvel=\"" + Num(m.rvel_deg_per_s) +
         "\" blend=\"" + m.blend + "\" leave=\"" + Num(m.leave_mm) +
         "\" reach=\"" + Num(m.reach_mm) + "\" />\n";
}

std::string DataOpen(const std::string& name, const std::string& type,
                     std::size_t size) {
  return "    <Data name=\"" + name +
         "\" access=\"public\" xsi:type=\"array\" type=\"" + type +
         "\" size=\"" + std::to_string(size) + "\">\n";
}

std::string NumArray(const std::string& name, const std::vector<double>& v) {
  std::string out = DataOpen(name, "num", v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    out += "      <Value key=\"" + std::to_string(i) + "\" value=\"" +
           Num(v[i]) + "\" />\n";
  }
  return out + "    </Data>\n";
}

std::string Dio(const std::string& name, const std::string& link) {
  return DataOpen(name, "dio", 1) + "      <Value key=\"0\" link=\"" + link +
         "\" />\n    </Data>\n";
}

bool IsMaster(const Val3Application& app) { return app.role == "master"; }

// The comment lines every program begins with.
std::string Header(const Val3Application& app) {
  std::string h = "  // utcell job " + Safe(app.job_id) + ", " + app.role +
                  " (" + Safe(app.model) + ")\n  // part: " + Safe(app.part) +
                  "\n  // cell: " + Safe(app.cell) + "\n";
  if (app.positioner) {
    h += "  // the plan turns the part on the positioner (the master's "
         "external axis):\n  // this program does not drive it\n";
  }
  return h;
}

std::string ProgramsOpen() {
  return "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<Programs xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
         "xmlns=\"http://www.staubli.com/robotics/VAL3/Program/2\">\n";
}

std::string Program(const std::string& name, const std::string& locals,
                    const std::string& code) {
  return ProgramsOpen() + "  <Program name=\"" + name +
         "\" access=\"public\">\n    <Locals>\n" + locals +
         "    </Locals>\n    <Code><![CDATA[begin\n" + code +
         "end\n]]></Code>\n  </Program>\n</Programs>\n";
}

std::string Local(const std::string& name, const std::string& type) {
  return "      <Local name=\"" + name + "\" type=\"" + type +
         "\" xsi:type=\"array\" size=\"1\" />\n";
}

}  // namespace

Val3Config Val3ConfigOf(const kinematics::OpwModel& model,
                        const kinematics::Joints& q) {
  const kinematics::Configuration c = kinematics::ConfigurationOf(model, q);
  Val3Config v;
  v.righty = c.shoulder == kinematics::Shoulder::kBack;
  // The controller's own joint values (signs +1, offsets 0 on the Stäubli
  // arms): VAL3 names the elbow and wrist by the sign of J3 and J5.
  v.enegative = q[2] < 0.0;
  v.wnegative = q[4] < 0.0;
  return v;
}

Val3Pose Val3PoseOf(const Eigen::Isometry3d& X) {
  const geometry::EulerXyz e = geometry::EulerXyzFromRotation(X.linear());
  return {X.translation().x(),     X.translation().y(),
          X.translation().z(),     e.alpha_rad * kDegPerRad,
          e.beta_rad * kDegPerRad, e.gamma_rad * kDegPerRad};
}

Eigen::Isometry3d IsometryOf(const Val3Pose& p) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = geometry::RotationFromEulerXyz(
      {p.rx_deg / kDegPerRad, p.ry_deg / kDegPerRad, p.rz_deg / kDegPerRad});
  X.translation() = Eigen::Vector3d(p.x_mm, p.y_mm, p.z_mm);
  return X;
}

void ValidateApplication(const Val3Application& app) {
  if (app.role != "master" && app.role != "slave")
    throw InvalidArgument("role", "must be master or slave");
  if (app.points == 0) throw InvalidArgument("points", "must be at least 1");
  std::size_t next = 0;
  for (const Val3Run& r : app.runs) {
    if (r.first != next || r.last < r.first)
      throw InvalidArgument("runs", "must cover the points in order");
    next = r.last + 1;
  }
  if (next != app.points)
    throw InvalidArgument("runs", "must cover all the points");
}

std::string Val3ProjectXml(const Val3Application& app) {
  ValidateApplication(app);
  // s7.3.1: the oldest VAL3 7 version the project format names; SRS opens
  // a project of an older version in a newer one and offers to upgrade it.
  return "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
         "<!-- utcell job " +
         Safe(app.job_id) + ", " + app.role +
         " -->\n"
         "<Project xmlns=\"http://www.staubli.com/robotics/VAL3/Project/3\">\n"
         "  <Parameters version=\"s7.3.1\" stackSize=\"5000\" "
         "millimeterUnit=\"true\" />\n"
         "  <Programs>\n"
         "    <Program file=\"start.pgx\" />\n"
         "    <Program file=\"stop.pgx\" />\n"
         "    <Program file=\"scan.pgx\" />\n"
         "  </Programs>\n"
         "  <Database>\n"
         "    <Data file=\"" +
         app.role +
         ".dtx\" />\n"
         "  </Database>\n"
         "  <Libraries />\n"
         "</Project>\n";
}

std::string Val3StartXml(const Val3Application& app) {
  ValidateApplication(app);
  return Program("start", "",
                 Header(app) + "  cls()\n  putln(\"utcell " + app.role +
                     ": scan of job " + Safe(app.job_id) +
                     "\")\n  call scan()\n  putln(\"utcell " + app.role +
                     ": done\")\n");
}

std::string Val3StopXml(const Val3Application& app) {
  ValidateApplication(app);
  // Leaves the handshake's outputs low, so that a restarted pair does not
  // see a stale "ready" (and the acquisition board no line).
  std::string code = Header(app) + "  dReady = false\n";
  if (IsMaster(app)) code += "  dLineStart = false\n";
  return Program("stop", "", code);
}

std::string Val3ScanXml(const Val3Application& app) {
  ValidateApplication(app);
  const bool master = IsMaster(app);
  std::string code = Header(app);
  code +=
      "  // pScan holds the plan's points in this arm's base (world), the\n"
      "  // TCP of tProbe at each; nRunFirst/nRunLast/nRunLine cut them into\n"
      "  // runs: a scan line (nRunLine >= 0) or the moves between lines\n"
      "  // (-1: the lead-in, the lead-out, each line change).\n"
      "  // The two arms start every line together, by a handshake on two\n"
      "  // digital I/O lines wired across (dReady, an output of this arm, is\n"
      "  // dPeerReady, an input, of the other): each arm, at the line's "
      "first\n"
      "  // point, raises dReady and waits for dPeerReady, then lowers it and\n"
      "  // waits for dPeerReady to fall, so that neither can take the next\n"
      "  // line's handshake for this one. Each arm stops at a line's last\n"
      "  // point (waitEndMove) instead of blending into the next move.\n";
  if (master) {
    code +=
        "  // The master raises dLineStart (the acquisition board's line\n"
        "  // gate) once both arms are at the line's start and lowers it when\n"
        "  // the line's last point is reached.\n";
  }
  code +=
      "  dReady = false\n"
      "  movej(pScan[0], tProbe, mApproach)\n"
      "  waitEndMove()\n"
      "  for l = 0 to size(nRunFirst) - 1\n"
      "    i = nRunFirst[l]\n"
      "    if nRunLine[l] >= 0\n"
      "      // the line's first point, reached and settled\n"
      "      movel(pScan[i], tProbe, mScan)\n"
      "      waitEndMove()\n"
      "      dReady = true\n"
      "      wait(dPeerReady == true)\n";
  if (master) code += "      dLineStart = true\n";
  code +=
      "      dReady = false\n"
      "      wait(dPeerReady == false)\n"
      "      i = i + 1\n"
      "    endIf\n"
      "    while i <= nRunLast[l]\n"
      "      movel(pScan[i], tProbe, mScan)\n"
      "      i = i + 1\n"
      "    endWhile\n";
  // Both arms settle at a line's last point: a movel blends (mScan's leave)
  // into the next move once one is queued, so an arm that went on to the
  // line change would leave its line up to `leave` mm before the end, its
  // probe off the other's axis while the master still acquires.
  code +=
      "    if nRunLine[l] >= 0\n"
      "      waitEndMove()\n";
  if (master) code += "      dLineStart = false\n";
  code += "    endIf\n";
  code +=
      "  endFor\n"
      "  waitEndMove()\n";
  return Program("scan", Local("l", "num") + Local("i", "num"), code);
}

Val3DataWriter::Val3DataWriter(const Val3Application& app, Sink sink)
    : app_(app), sink_(std::move(sink)) {
  ValidateApplication(app_);
}

void Val3DataWriter::Begin() {
  if (state_ != 0) throw std::logic_error("Val3DataWriter::Begin twice");
  state_ = 1;
  const bool master = IsMaster(app_);
  std::string out =
      "<?xml version=\"1.0\" encoding=\"utf-8\"?>\n"
      "<!-- utcell job " +
      Safe(app_.job_id) + ", " + app_.role + " (" + Safe(app_.model) +
      "), part " + Safe(app_.part) + ", cell " + Safe(app_.cell) +
      " -->\n"
      "<Database xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xmlns=\"http://www.staubli.com/robotics/VAL3/Data/2\">\n"
      "  <Datas>\n";
  out += "    <!-- the probe's TCP on the flange (X_flange_tcp) -->\n";
  out += DataOpen("tProbe", "tool", 1) + "      <Value key=\"0\" " +
         PoseAttributes(app_.tool) +
         " fatherId=\"flange[0]\" />\n    </Data>\n";
  out += "    <!-- along the scan: the scan speed and pitch -->\n";
  out +=
      DataOpen("mScan", "mdesc", 1) + MdescValue(app_.scan) + "    </Data>\n";
  out += DataOpen("mApproach", "mdesc", 1) + MdescValue(app_.approach) +
         "    </Data>\n";
  out +=
      "    <!-- the line handshake: dReady of each arm is wired to dPeerReady "
      "of the other; adapt the links to the controller's I/O -->\n";
  out += Dio("dReady", "BasicIO-1\\%Q0");
  out += Dio("dPeerReady", "BasicIO-1\\%I0");
  if (master) {
    out += "    <!-- the acquisition board's line gate -->\n";
    out += Dio("dLineStart", "BasicIO-1\\%Q1");
  }
  std::vector<double> first, last, line;
  for (const Val3Run& r : app_.runs) {
    first.push_back(static_cast<double>(r.first));
    last.push_back(static_cast<double>(r.last));
    line.push_back(r.line);
  }
  out += NumArray("nRunFirst", first) + NumArray("nRunLast", last) +
         NumArray("nRunLine", line);
  out += DataOpen("pScan", "pointRx", app_.points);
  sink_(out);
}

void Val3DataWriter::Point(const Val3Pose& p, const Val3Config& c) {
  if (state_ != 1) throw std::logic_error("Val3DataWriter::Point outside");
  if (written_ >= app_.points)
    throw std::logic_error("Val3DataWriter::Point past pScan's size");
  buffer_.clear();
  buffer_ += "      <Value key=\"";
  buffer_ += std::to_string(written_);
  buffer_ += "\" ";
  buffer_ += PoseAttributes(p);
  buffer_ += c.righty ? " shoulder=\"righty\"" : " shoulder=\"lefty\"";
  buffer_ += c.enegative ? " elbow=\"enegative\"" : " elbow=\"epositive\"";
  buffer_ += c.wnegative ? " wrist=\"wnegative\"" : " wrist=\"wpositive\"";
  buffer_ += " fatherId=\"world[0]\" />\n";
  sink_(buffer_);
  ++written_;
}

void Val3DataWriter::Axis(double deg) {
  if (!has_axis()) throw std::logic_error("Val3DataWriter::Axis: no axis");
  if (state_ == 1) {
    if (written_ != app_.points)
      throw std::logic_error("Val3DataWriter::Axis before pScan is full");
    state_ = 2;
    written_ = 0;
    sink_(
        "    </Data>\n"
        "    <!-- the positioner (the master's external axis) at each point "
        "of pScan, deg: not driven by these programs -->\n" +
        DataOpen("nPositionerDeg", "num", app_.points));
  }
  if (state_ != 2 || written_ >= app_.points)
    throw std::logic_error("Val3DataWriter::Axis outside");
  buffer_ = "      <Value key=\"" + std::to_string(written_) + "\" value=\"" +
            Num(deg) + "\" />\n";
  sink_(buffer_);
  ++written_;
}

void Val3DataWriter::End() {
  if (state_ != (has_axis() ? 2 : 1))
    throw std::logic_error("Val3DataWriter::End outside");
  if (written_ != app_.points)
    throw std::logic_error("Val3DataWriter::End before its array is full");
  state_ = 3;
  sink_("    </Data>\n  </Datas>\n</Database>\n");
}

}  // namespace utcell::programs
