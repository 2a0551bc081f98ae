// The robot programs of a plan over HTTP (api/program_routes.cc): the VAL3
// zip unzipped with python3's zipfile, the joint targets against the
// trajectory route, the setpoints at the controller's cycle, and the
// refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "engine/kinematics/staubli.h"
#include "scan_requests.h"
#include "server_process.h"

namespace utcell::testing {
namespace {

const char* kBox = R"({
  "name": "PMMA box of seed 000", "material": "pmma",
  "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
            "height_mm": 400, "thickness_mm": 12}})";

std::vector<std::vector<double>> CsvRows(const std::string& body,
                                         std::string* head) {
  std::istringstream in(body);
  std::getline(in, *head);
  std::vector<std::vector<double>> rows;
  for (std::string line; std::getline(in, line);) {
    std::vector<double> row;
    std::istringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');)
      row.push_back(std::stod(c));
    rows.push_back(row);
  }
  return rows;
}

class ProgramRoutes : public ::testing::Test {
 protected:
  void SetUp() override {
    server_.emplace(dir_.path() / "p.db");
    client_.emplace(server_->port());
    part_ = client_->Request("POST", "/api/v1/parts", kBox).Json()["id"];
    nlohmann::json job =
        RasterScanJob(part_, 150, 350, 150, 250, 2.0, 50, "fast");
    job["mode"] = "plan";
    job["scan"]["step_pitch_mm"] = 10;
    job.erase("emulation");
    auto r = client_->Post("/api/v1/jobs", job);
    ASSERT_EQ(r.status, 202) << r.body;
    plan_ = r.Json()["id"];
    ASSERT_EQ(WaitForJob(*client_, plan_, IsTerminal)["state"], "completed");
  }
  TempDir dir_;
  std::optional<ServerProcess> server_;
  std::optional<HttpClient> client_;
  std::string part_, plan_;
};

TEST_F(ProgramRoutes, Val3ZipHoldsAnApplicationPerRobot) {
  auto zip = client_->Get("/api/v1/jobs/" + plan_ + "/programs/val3.zip");
  ASSERT_EQ(zip.status, 200) << zip.body.substr(0, 300);
  EXPECT_EQ(zip.Header("content-type"), "application/zip");
  const auto file = dir_.path() / "v.zip";
  std::ofstream(file, std::ios::binary) << zip.body;
  const auto listing = dir_.path() / "v.txt";
  // Lists the entries and checks every XML entry parses and pScan's size.
  const std::string cmd =
      "python3 -c \"import sys, zipfile, xml.etree.ElementTree as E\n"
      "z = zipfile.ZipFile(sys.argv[1])\n"
      "assert z.testzip() is None\n"
      "for n in sorted(z.namelist()):\n"
      "  print(n)\n"
      "  if n.endswith('x'):\n"
      "    r = E.fromstring(z.read(n))\n"
      "    for d in "
      "r.iter('{http://www.staubli.com/robotics/VAL3/Data/2}Data'):\n"
      "      if d.get('name') == 'pScan': print('pScan', d.get('size'), "
      "len(list(d)))\n"
      "\" " +
      file.string() + " > " + listing.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(listing);
  std::string text((std::istreambuf_iterator<char>(in)), {});
  auto trajectory =
      client_->Get("/api/v1/jobs/" + plan_ + "/trajectory?limit=1").Json();
  const std::string n = std::to_string(trajectory["count"].get<int>());
  const std::string pscan = "pScan " + n + " " + n + "\n";
  EXPECT_EQ(text,
            "master/\nmaster/master.dtx\n" + pscan +
                "master/master.pjx\nmaster/scan.pgx\nmaster/start.pgx\n"
                "master/stop.pgx\nslave/\nslave/scan.pgx\nslave/slave.dtx\n" +
                pscan + "slave/slave.pjx\nslave/start.pgx\nslave/stop.pgx\n");

  // Each robot's pScan is the trajectory route's X_base_tool (to the
  // route's 10 digits), its config the planned joints' (shoulder from the
  // joints as the writer's unit tests check against the kinematics).
  for (const std::string robot : {"master", "slave"}) {
    const auto points = dir_.path() / (robot + ".txt");
    const std::string dump =
        "python3 -c \"import sys, zipfile, xml.etree.ElementTree as E\n"
        "z = zipfile.ZipFile(sys.argv[1])\n"
        "r = E.fromstring(z.read(sys.argv[2]))\n"
        "for d in "
        "r.iter('{http://www.staubli.com/robotics/VAL3/Data/2}Data'):\n"
        "  if d.get('name') == 'pScan':\n"
        "    for v in d: print(*[v.get(k) for k in ('x','y','z','rx','ry','rz',"
        "'elbow','wrist')])\n"
        "\" " +
        file.string() + " " + robot + "/" + robot + ".dtx > " + points.string();
    ASSERT_EQ(std::system(dump.c_str()), 0);
    auto t =
        client_->Get("/api/v1/jobs/" + plan_ + "/trajectory?robot=" + robot)
            .Json();
    std::ifstream pin(points);
    std::size_t i = 0;
    for (std::string line; std::getline(pin, line); ++i) {
      ASSERT_LT(i, t["points"].size());
      std::istringstream row(line);
      double v[6];
      std::string elbow, wrist;
      for (double& x : v) row >> x;
      row >> elbow >> wrist;
      const auto& p = t["points"][i];
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(v[k], p["X_base_tool"]["position_mm"][k].get<double>(),
                    1e-5);
        EXPECT_NEAR(v[3 + k],
                    p["X_base_tool"]["euler_xyz_deg"][k].get<double>(), 1e-7);
      }
      EXPECT_EQ(elbow, p["joints_deg"][2].get<double>() < 0 ? "enegative"
                                                            : "epositive");
      EXPECT_EQ(wrist, p["joints_deg"][4].get<double>() < 0 ? "wnegative"
                                                            : "wpositive");
    }
    EXPECT_EQ(i, t["points"].size());
  }
}

TEST_F(ProgramRoutes, AScanJobHasTheProgramsOfItsPlan) {
  auto r = client_->Post("/api/v1/jobs", RasterScanJob(part_, 200, 230, 190,
                                                       200, 1.0, 50, "fast"));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = r.Json()["id"];
  ASSERT_EQ(WaitForJob(*client_, id, IsTerminal)["state"], "completed");
  auto zip = client_->Get("/api/v1/jobs/" + id + "/programs/val3.zip");
  EXPECT_EQ(zip.status, 200) << zip.body.substr(0, 300);
  EXPECT_EQ(zip.body.substr(0, 2), "PK");
  std::string head;
  auto rows = CsvRows(
      client_->Get("/api/v1/jobs/" + id + "/programs/joints.csv").body, &head);
  auto t = client_->Get("/api/v1/jobs/" + id + "/trajectory?limit=1").Json();
  EXPECT_EQ(rows.size(), t["count"].get<std::size_t>());
}

TEST_F(ProgramRoutes, AFailedPlanHasNoProgramsAndSaysWhy) {
  // Seed 000 Fig. 2: the probe on the master's flange collides inside the
  // box.
  nlohmann::json job =
      RasterScanJob(part_, 150, 350, 150, 250, 2.0, 50, "fast");
  job["mode"] = "plan";
  job["scan"]["surface"] = "x-";
  job["scan"]["step_pitch_mm"] = 10;
  job["cell"]["master_tool"] = "probe";
  job.erase("emulation");
  const std::string id = client_->Post("/api/v1/jobs", job).Json()["id"];
  ASSERT_EQ(WaitForJob(*client_, id, IsTerminal)["state"], "failed");
  for (const char* what : {"val3.zip", "joints.csv"}) {
    auto r = client_->Get("/api/v1/jobs/" + id + "/programs/" + what);
    EXPECT_EQ(r.status, 422) << what;
    EXPECT_NE(r.body.find("failed"), std::string::npos) << r.body;
  }
}

TEST_F(ProgramRoutes, JointTargetsAreTheTrajectorysJoints) {
  for (const std::string robot : {"master", "slave"}) {
    auto csv = client_->Get("/api/v1/jobs/" + plan_ +
                            "/programs/joints.csv?robot=" + robot);
    ASSERT_EQ(csv.status, 200) << csv.body.substr(0, 300);
    EXPECT_EQ(csv.Header("content-type"), "text/csv");
    std::string head;
    auto rows = CsvRows(csv.body, &head);
    EXPECT_EQ(head, "index,line,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg");
    auto t =
        client_->Get("/api/v1/jobs/" + plan_ + "/trajectory?robot=" + robot)
            .Json();
    ASSERT_EQ(rows.size(), t["points"].size());
    for (std::size_t i = 0; i < rows.size(); ++i) {
      const auto& p = t["points"][i];
      EXPECT_EQ(rows[i][0], static_cast<double>(i));
      EXPECT_EQ(rows[i][1], p["line"].get<double>());
      for (int j = 0; j < 6; ++j) {
        EXPECT_NEAR(rows[i][2 + j], p["joints_deg"][j].get<double>(), 1e-7)
            << robot << " point " << i << " J" << j + 1;
      }
    }
  }
}

TEST_F(ProgramRoutes, SetpointsRunFromTheFirstTargetToTheLastWithinTheSpeeds) {
  const kinematics::OpwModel models[] = {kinematics::Rx160(),
                                         kinematics::Tx90Xl()};
  int r = 0;
  for (const std::string robot : {"master", "slave"}) {
    std::string head;
    auto targets = CsvRows(client_
                               ->Get("/api/v1/jobs/" + plan_ +
                                     "/programs/joints.csv?robot=" + robot)
                               .body,
                           &head);
    auto csv = client_->Get("/api/v1/jobs/" + plan_ +
                            "/programs/joints.csv?cycle_ms=4&robot=" + robot);
    ASSERT_EQ(csv.status, 200) << csv.body.substr(0, 300);
    auto rows = CsvRows(csv.body, &head);
    EXPECT_EQ(head, "t_s,s_mm,j1_deg,j2_deg,j3_deg,j4_deg,j5_deg,j6_deg");
    ASSERT_GT(rows.size(), targets.size());
    for (int j = 0; j < 6; ++j) {
      EXPECT_NEAR(rows.front()[2 + j], targets.front()[2 + j], 1e-6);
      EXPECT_NEAR(rows.back()[2 + j], targets.back()[2 + j], 1e-6);
    }
    for (std::size_t k = 1; k < rows.size(); ++k) {
      const double dt = rows[k][0] - rows[k - 1][0];
      ASSERT_GT(dt, 0.0) << k;
      EXPECT_LE(dt, 0.004 + 1e-6);
      EXPECT_GE(rows[k][1], rows[k - 1][1]);
      for (int j = 0; j < 6; ++j) {
        const double speed_deg_per_s =
            std::abs(rows[k][2 + j] - rows[k - 1][2 + j]) / dt;
        EXPECT_LE(speed_deg_per_s,
                  models[r].max_speed_rad_per_s[j] * 180 / M_PI * (1 + 1e-6))
            << robot << " J" << j + 1 << " cycle " << k;
      }
    }
    ++r;
  }
}

TEST_F(ProgramRoutes, BadParametersUnknownAndRunningJobsAreRefused) {
  const std::string base = "/api/v1/jobs/" + plan_ + "/programs/joints.csv";
  auto bad_robot = client_->Get(base + "?robot=third");
  EXPECT_EQ(bad_robot.status, 422);
  EXPECT_NE(bad_robot.body.find("/query/robot"), std::string::npos);
  for (const char* cycle : {"0", "-4", "abc", "5000"}) {
    auto bad = client_->Get(base + "?cycle_ms=" + cycle);
    EXPECT_EQ(bad.status, 422) << cycle;
    EXPECT_NE(bad.body.find("cycle_ms"), std::string::npos) << bad.body;
  }
  EXPECT_EQ(
      client_->Get("/api/v1/jobs/0000000000000000/programs/val3.zip").status,
      404);
  EXPECT_EQ(
      client_->Get("/api/v1/jobs/0000000000000000/programs/joints.csv").status,
      404);
  // A scan on the real-time clock is running while it is asked for.
  auto r = client_->Post(
      "/api/v1/jobs",
      RasterScanJob(part_, 100, 400, 190, 230, 0.5, 50, "realtime"));
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string running = r.Json()["id"];
  auto zip = client_->Get("/api/v1/jobs/" + running + "/programs/val3.zip");
  EXPECT_EQ(zip.status, 409) << zip.body;
  auto csv = client_->Get("/api/v1/jobs/" + running + "/programs/joints.csv");
  EXPECT_EQ(csv.status, 409) << csv.body;
  client_->Request("POST", "/api/v1/jobs/" + running + "/cancel", "");
}

// The export uploaded again (POST /api/v1/programs): the VAL3 reader finds
// every plan point as a move target of each robot, one handshake per scan
// line of the plan's report; a tampered copy (an unknown statement, an entry
// outside the layout) is refused naming its file and stores nothing.
TEST_F(ProgramRoutes, TheExportUploadsAndReadsBack) {
  auto zip = client_->Get("/api/v1/jobs/" + plan_ + "/programs/val3.zip");
  ASSERT_EQ(zip.status, 200);
  auto r = client_->Request("POST", "/api/v1/programs?name=plan", zip.body,
                            "application/zip");
  ASSERT_EQ(r.status, 201) << r.body;
  const auto program = r.Json();
  EXPECT_EQ(r.Header("location"),
            "/api/v1/programs/" + program["id"].get<std::string>());
  const int n = client_->Get("/api/v1/jobs/" + plan_ + "/trajectory?limit=1")
                    .Json()["count"];
  const auto report = client_->Get("/api/v1/jobs/" + plan_ + "/report").Json();
  for (const char* robot : {"master", "slave"}) {
    const auto& s = program["robots"][robot];
    EXPECT_EQ(s["points"], n) << robot;
    EXPECT_EQ(s["targets"], n) << robot;
    EXPECT_EQ(s["moves"]["movel"], n) << robot;
    EXPECT_EQ(s["lines"], report["lines"]) << robot;
    EXPECT_EQ(s["gated_lines"],
              std::string(robot) == "master" ? report["lines"].get<int>() : 0)
        << robot;
  }
  EXPECT_EQ(program["agreement"]["ok"], true) << program["agreement"];
  auto got =
      client_->Get("/api/v1/programs/" + program["id"].get<std::string>());
  EXPECT_EQ(got.Json(), program);

  // The same zip with an entry outside the layout: python3's zipfile
  // appends it.
  const auto file = dir_.path() / "e.zip";
  std::ofstream(file, std::ios::binary) << zip.body;
  const std::string cmd =
      "python3 -c \"import sys, zipfile\n"
      "zipfile.ZipFile(sys.argv[1], 'a').writestr('master/../../x', 'x')\" " +
      file.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream in(file, std::ios::binary);
  const std::string evil((std::istreambuf_iterator<char>(in)), {});
  auto bad =
      client_->Request("POST", "/api/v1/programs", evil, "application/zip");
  EXPECT_EQ(bad.status, 422) << bad.body;
  EXPECT_EQ(bad.Json()["file"], "master/../../x") << bad.body;
  EXPECT_EQ(client_->Get("/api/v1/programs").Json()["items"].size(), 1u);
  EXPECT_EQ(client_
                ->Request("DELETE", "/api/v1/programs/" +
                                        program["id"].get<std::string>())
                .status,
            204);
  EXPECT_EQ(client_->Get("/api/v1/programs").Json()["items"].size(), 0u);
}

// Every number of `a` within `tol` of `b`'s at the same place, the rest
// equal; the first place that differs, or "".
std::string FirstDifference(const nlohmann::json& a, const nlohmann::json& b,
                            double tol, const std::string& at = "") {
  if (a.is_number() && b.is_number()) {
    return std::abs(a.get<double>() - b.get<double>()) <= tol
               ? ""
               : at + ": " + a.dump() + " vs " + b.dump();
  }
  if (a.type() != b.type() || a.size() != b.size())
    return at + ": " + a.dump().substr(0, 80) + " vs " + b.dump().substr(0, 80);
  if (a.is_object()) {
    for (const auto& [k, v] : a.items()) {
      if (!b.contains(k)) return at + "/" + k + " missing";
      auto d = FirstDifference(v, b[k], tol, at + "/" + k);
      if (!d.empty()) return d;
    }
    return "";
  }
  if (a.is_array()) {
    for (std::size_t i = 0; i < a.size(); ++i) {
      auto d = FirstDifference(a[i], b[i], tol, at + "/" + std::to_string(i));
      if (!d.empty()) return d;
    }
    return "";
  }
  return a == b ? "" : at + ": " + a.dump() + " vs " + b.dump();
}

// Issue 28's round trip: the plan's programs exported, uploaded and scanned
// with ("motion": val3) give the A-scans of the direct scan of the same
// request at the same positions (within 0.01 mm) and the same C-scan
// (within the noise: 0.5 dB).
TEST_F(ProgramRoutes, AScanFromTheUploadedExportIsTheDirectScan) {
  auto zip = client_->Get("/api/v1/jobs/" + plan_ + "/programs/val3.zip");
  ASSERT_EQ(zip.status, 200);
  auto up =
      client_->Request("POST", "/api/v1/programs", zip.body, "application/zip");
  ASSERT_EQ(up.status, 201) << up.body;
  const std::string program = up.Json()["id"];
  nlohmann::json direct_job =
      RasterScanJob(part_, 150, 350, 150, 250, 2.0, 50, "fast");
  direct_job["scan"]["step_pitch_mm"] = 10;
  nlohmann::json val3_job = direct_job;
  val3_job["motion"] = {{"type", "val3"}, {"program_id", program}};
  std::string ids[2];
  for (int k = 0; k < 2; ++k) {
    auto r = client_->Post("/api/v1/jobs", k == 0 ? direct_job : val3_job);
    ASSERT_EQ(r.status, 202) << r.body;
    ids[k] = r.Json()["id"];
  }
  for (const auto& id : ids) {
    const auto job = WaitForJob(*client_, id, IsTerminal);
    ASSERT_EQ(job["state"], "completed") << job.dump();
  }
  // The job keeps its motion; its report says where its joints came from.
  EXPECT_EQ(client_->Get("/api/v1/jobs/" + ids[1]).Json()["request"]["motion"],
            val3_job["motion"]);
  const auto report = client_->Get("/api/v1/jobs/" + ids[1] + "/report").Json();
  EXPECT_EQ(report["motion"]["program_id"], program);
  EXPECT_EQ(report["motion"]["points"], report["points"]);
  // The controllers ran the programs' VAL3 motion: setpoints at the 4 ms
  // cycle (more than the points: 2 mm at 50 mm/s is 10 cycles), the TCP on
  // the movels' lines within microns between them, the two arms' lines
  // alike (no arm held at a handshake).
  EXPECT_LT(report["motion"]["max_movel_off_mm"].get<double>(), 0.001);
  EXPECT_EQ(report["motion"]["cycle_ms"], 4);
  EXPECT_GT(report["motion"]["setpoints"].get<int>(),
            5 * report["points"].get<int>());
  EXPECT_EQ(report["motion"]["holds"], 0);
  EXPECT_GT(report["motion"]["duration_s"].get<double>(), 0);
  // Its setpoints are not the raster's time law: not served as such.
  auto csv = client_->Get("/api/v1/jobs/" + ids[1] +
                          "/programs/joints.csv?robot=master&cycle_ms=4");
  EXPECT_EQ(csv.status, 422) << csv.body.substr(0, 200);
  EXPECT_NE(csv.body.find("VAL3"), std::string::npos) << csv.body;
  EXPECT_FALSE(client_->Get("/api/v1/jobs/" + ids[0] + "/report")
                   .Json()
                   .contains("motion"));
  const auto acq0 =
      client_->Get("/api/v1/jobs/" + ids[0] + "/artifacts/acquisition.json")
          .Json();
  const auto acq1 =
      client_->Get("/api/v1/jobs/" + ids[1] + "/artifacts/acquisition.json")
          .Json();
  ASSERT_EQ(acq0["records"], acq1["records"]);
  const int records = acq0["records"];
  ASSERT_GT(records, 1000);
  double worst = 0;
  for (int i = 0; i < records; i += 7) {
    const auto a =
        client_->Get("/api/v1/jobs/" + ids[0] + "/ascans/" + std::to_string(i))
            .Json();
    const auto b =
        client_->Get("/api/v1/jobs/" + ids[1] + "/ascans/" + std::to_string(i))
            .Json();
    for (int c = 0; c < 3; ++c) {
      worst = std::max(worst, std::abs(a["position_mm"][c].get<double>() -
                                       b["position_mm"][c].get<double>()));
    }
  }
  EXPECT_LT(worst, 0.01);
  const auto c0 = client_->Get("/api/v1/jobs/" + ids[0] + "/cscan.json");
  const auto c1 = client_->Get("/api/v1/jobs/" + ids[1] + "/cscan.json");
  ASSERT_EQ(c0.status, 200);
  EXPECT_EQ(FirstDifference(c0.Json(), c1.Json(), 0.5), "");

  // Programs of another raster (the plan's points, a scan of half the
  // region) fail the job naming the point; unknown programs are a 422.
  nlohmann::json other = val3_job;
  other["scan"]["region_mm"]["u"] = {150, 250};
  auto r = client_->Post("/api/v1/jobs", other);
  ASSERT_EQ(r.status, 202) << r.body;
  const auto failed = WaitForJob(*client_, r.Json()["id"], IsTerminal);
  EXPECT_EQ(failed["state"], "failed");
  EXPECT_NE(failed["error"]["detail"].get<std::string>().find("point"),
            std::string::npos)
      << failed.dump();
  other = val3_job;
  other["motion"]["program_id"] = "0000000000000000";
  auto bad = client_->Post("/api/v1/jobs", other);
  EXPECT_EQ(bad.status, 422);
  EXPECT_NE(bad.body.find("/motion/program_id"), std::string::npos);
  other["motion"] = {{"type", "movel"}, {"program_id", program}};
  bad = client_->Post("/api/v1/jobs", other);
  EXPECT_EQ(bad.status, 422);
  EXPECT_NE(bad.body.find("/motion/type"), std::string::npos);
}

// The slave's points 1 mm off its probe's axis (x + 1 in its base): the
// programs agree point by point and upload, but the probes are not coaxial;
// the scan fails in the cell stage naming the first point and the slave.
TEST_F(ProgramRoutes, ProgramsWhoseProbesAreNotCoaxialFailTheScanAtTheirPoint) {
  auto zip = client_->Get("/api/v1/jobs/" + plan_ + "/programs/val3.zip");
  ASSERT_EQ(zip.status, 200);
  const auto in = dir_.path() / "in.zip";
  const auto out = dir_.path() / "out.zip";
  std::ofstream(in, std::ios::binary) << zip.body;
  // pScan's values are the lines with a shoulder; the tool's x stays.
  const auto script = dir_.path() / "move.py";
  std::ofstream(script) << R"py(import sys, re, zipfile
a = zipfile.ZipFile(sys.argv[1])
b = zipfile.ZipFile(sys.argv[2], 'w', zipfile.ZIP_DEFLATED)
def move(line):
    if b'shoulder=' not in line:
        return line
    return re.sub(rb' x="([^"]+)"',
                  lambda m: b' x="%r"' % (float(m.group(1)) + 1), line)
for n in a.namelist():
    t = a.read(n)
    if n == 'slave/slave.dtx':
        t = b'\n'.join(move(l) for l in t.split(b'\n'))
    b.writestr(n, t)
b.close()
)py";
  const std::string cmd =
      "python3 " + script.string() + " " + in.string() + " " + out.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  std::ifstream f(out, std::ios::binary);
  const std::string moved((std::istreambuf_iterator<char>(f)), {});
  auto up =
      client_->Request("POST", "/api/v1/programs", moved, "application/zip");
  ASSERT_EQ(up.status, 201) << up.body;
  EXPECT_EQ(up.Json()["agreement"]["ok"], true);
  nlohmann::json job =
      RasterScanJob(part_, 150, 350, 150, 250, 2.0, 50, "fast");
  job["scan"]["step_pitch_mm"] = 10;
  job["motion"] = {{"type", "val3"}, {"program_id", up.Json()["id"]}};
  auto r = client_->Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 202) << r.body;
  const auto failed = WaitForJob(*client_, r.Json()["id"], IsTerminal);
  ASSERT_EQ(failed["state"], "failed") << failed.dump();
  const std::string detail = failed["error"]["detail"];
  EXPECT_NE(detail.find("point 0 (slave/scan.pgx:"), std::string::npos)
      << detail;
  EXPECT_NE(detail.find("slave's flange is 1 mm"), std::string::npos) << detail;
  EXPECT_EQ(failed["error"]["stage"], "cell") << failed.dump();
}

}  // namespace
}  // namespace utcell::testing
