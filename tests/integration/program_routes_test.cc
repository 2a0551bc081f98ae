// The robot programs of a plan over HTTP (api/program_routes.cc): the VAL3
// zip unzipped with python3's zipfile, the joint targets against the
// trajectory route, the setpoints at the controller's cycle, and the
// refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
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
  // Plan job `job_id`'s val3.zip, saved as `name` in the test's folder.
  std::filesystem::path SaveVal3Zip(const std::string& job_id,
                                    const std::string& name) {
    auto zip = client_->Get("/api/v1/jobs/" + job_id + "/programs/val3.zip");
    EXPECT_EQ(zip.status, 200) << zip.body.substr(0, 300);
    const auto path = dir_.path() / name;
    std::ofstream(path, std::ios::binary) << zip.body;
    return path;
  }
  // The zip that the python3 `script` (saved as `name`.py) writes from the
  // zip `in` into `name`.zip, called with `in`, the output and `args`.
  std::string RewriteZip(const std::string& name, const std::string& script,
                         const std::filesystem::path& in,
                         const std::string& args = "") {
    const auto py = dir_.path() / (name + ".py");
    const auto out = dir_.path() / (name + ".zip");
    std::ofstream(py) << script;
    const std::string cmd = "python3 " + py.string() + " " + in.string() + " " +
                            out.string() + " " + args;
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    std::ifstream f(out, std::ios::binary);
    return std::string((std::istreambuf_iterator<char>(f)), {});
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
  nlohmann::json estimates[2];
  for (int k = 0; k < 2; ++k) {
    auto r = client_->Post("/api/v1/jobs", k == 0 ? direct_job : val3_job);
    ASSERT_EQ(r.status, 202) << r.body;
    ids[k] = r.Json()["id"];
    estimates[k] = r.Json()["estimate"];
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
  // The memory estimate counted the executed setpoints, from the upload's
  // summary, before the job ran: at most a quarter above what it ran.
  ASSERT_TRUE(estimates[1].contains("executed_setpoints")) << estimates[1];
  EXPECT_FALSE(estimates[0].contains("executed_setpoints"));
  const double counted = estimates[1]["executed_setpoints"].get<double>();
  const double ran = report["motion"]["setpoints"].get<double>();
  EXPECT_GE(counted, ran);
  EXPECT_LE(counted, 1.25 * ran);
  std::cout << "executed setpoints: counted " << counted << ", ran " << ran
            << "\n";
  EXPECT_GT(estimates[1]["memory"]["peak_bytes"].get<double>(),
            estimates[0]["memory"]["peak_bytes"].get<double>());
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
  const auto in = SaveVal3Zip(plan_, "in.zip");
  // pScan's values are the lines with a shoulder; the tool's x stays.
  const std::string moved = RewriteZip("moved", R"py(import sys, re, zipfile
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
)py",
                                       in);
  ASSERT_FALSE(moved.empty());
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

// A scan on uploaded programs is refused at submission (422, nothing
// queued) when its memory estimate, which counts the programs' executed
// setpoints, is above --max-job-memory-bytes, while the same raster scan
// without the programs fits: the limit is set between the two estimates
// as a server without a limit gives them.
TEST_F(ProgramRoutes, AScanWhoseSetpointsDoNotFitTheMemoryLimitIsRefused) {
  auto zip = client_->Get("/api/v1/jobs/" + plan_ + "/programs/val3.zip");
  ASSERT_EQ(zip.status, 200);
  nlohmann::json direct_job =
      RasterScanJob(part_, 150, 350, 150, 250, 2.0, 50, "fast");
  direct_job["scan"]["step_pitch_mm"] = 10;
  double peak[2] = {0, 0};
  std::string ids[2];
  for (int k = 0; k < 2; ++k) {
    nlohmann::json job = direct_job;
    if (k == 1) {
      auto up = client_->Request("POST", "/api/v1/programs", zip.body,
                                 "application/zip");
      ASSERT_EQ(up.status, 201) << up.body;
      job["motion"] = {{"type", "val3"}, {"program_id", up.Json()["id"]}};
    }
    auto r = client_->Post("/api/v1/jobs", job);
    ASSERT_EQ(r.status, 202) << r.body;
    ids[k] = r.Json()["id"];
    peak[k] = r.Json()["estimate"]["memory"]["peak_bytes"].get<double>();
  }
  for (const auto& id : ids)
    client_->Request("POST", "/api/v1/jobs/" + id + "/cancel");
  ASSERT_LT(peak[0], peak[1]);
  const auto limit = static_cast<std::uint64_t>(0.5 * (peak[0] + peak[1]));
  ServerProcess limited(dir_.path() / "limited.db",
                        {"--max-job-memory-bytes", std::to_string(limit)});
  HttpClient client(limited.port());
  const std::string part =
      client.Request("POST", "/api/v1/parts", kBox).Json()["id"];
  auto up =
      client.Request("POST", "/api/v1/programs", zip.body, "application/zip");
  ASSERT_EQ(up.status, 201) << up.body;
  nlohmann::json job = RasterScanJob(part, 150, 350, 150, 250, 2.0, 50, "fast");
  job["scan"]["step_pitch_mm"] = 10;
  job["motion"] = {{"type", "val3"}, {"program_id", up.Json()["id"]}};
  auto r = client.Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 422) << r.body;
  EXPECT_NE(r.body.find("--max-job-memory-bytes"), std::string::npos);
  EXPECT_EQ(r.Json()["estimate"]["memory"]["peak_bytes"].get<double>(),
            peak[1]);
  EXPECT_EQ(client.Get("/api/v1/jobs").Json()["items"].size(), 0u);
  job.erase("motion");
  EXPECT_EQ(client.Post("/api/v1/jobs", job).status, 202);
}

// A scan on uploaded programs counts, in its planning, what it holds while
// it reads the stored zip again (the texts extracted, both robots read):
// `program_import_bytes`, from the upload's summary (`extracted_bytes`,
// `points`, `steps`). On a large upload (a plan of 60 501 points, 1 mm
// pitches) the import makes planning the peak: a server whose
// --max-job-memory-bytes lies between the estimate without the import and
// the estimate with it refuses the job at submission (422 naming the import,
// nothing queued); a limit above the estimate accepts it.
TEST_F(ProgramRoutes,
       AScanWhoseProgramImportDoesNotFitTheMemoryLimitIsRefused) {
  nlohmann::json job =
      RasterScanJob(part_, 100, 400, 100, 300, 1.0, 50, "fast");
  nlohmann::json plan = job;
  plan["mode"] = "plan";
  plan.erase("emulation");
  auto r = client_->Post("/api/v1/jobs", plan);
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string plan_id = r.Json()["id"];
  ASSERT_EQ(WaitForJob(*client_, plan_id, IsTerminal)["state"], "completed");
  auto zip = client_->Get("/api/v1/jobs/" + plan_id + "/programs/val3.zip");
  ASSERT_EQ(zip.status, 200);
  auto up =
      client_->Request("POST", "/api/v1/programs", zip.body, "application/zip");
  ASSERT_EQ(up.status, 201) << up.body;
  const nlohmann::json robots = up.Json()["robots"];
  double texts = 0;
  for (const char* robot : {"master", "slave"}) {
    ASSERT_TRUE(robots[robot].contains("extracted_bytes")) << robots;
    ASSERT_GT(robots[robot].value("steps", 0), 0) << robots;
    texts += robots[robot]["extracted_bytes"].get<double>();
  }
  // The extracted texts are the zip's content: larger than the zip.
  EXPECT_GT(texts, up.Json()["zip_bytes"].get<double>());
  job["motion"] = {{"type", "val3"}, {"program_id", up.Json()["id"]}};
  r = client_->Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 202) << r.body;
  client_->Request(
      "POST", "/api/v1/jobs/" + r.Json()["id"].get<std::string>() + "/cancel");
  const nlohmann::json estimate = r.Json()["estimate"];
  ASSERT_TRUE(estimate.contains("program_import_bytes")) << estimate;
  EXPECT_FALSE(estimate.contains("program_import_from_zip_size"));
  const double import = estimate["program_import_bytes"].get<double>();
  EXPECT_GT(import, texts);
  const nlohmann::json& memory = estimate["memory"];
  const double peak = memory["peak_bytes"].get<double>();
  ASSERT_EQ(memory["planning_bytes"].get<double>(), peak) << estimate;
  const double without =
      std::max({peak - import, memory["cell_setup_bytes"].get<double>(),
                memory["scanning_bytes"].get<double>(),
                memory["imaging_bytes"].get<double>()});
  ASSERT_LT(without, peak) << estimate;
  std::cout << "import: points " << estimate["points"] << ", zip "
            << up.Json()["zip_bytes"] << " B, texts " << texts
            << " B, program_import_bytes " << import << ", peak " << peak
            << " (without the import " << without << ")\n";
  for (const bool fits : {false, true}) {
    const auto limit =
        static_cast<std::uint64_t>(fits ? peak + 1 : 0.5 * (without + peak));
    ServerProcess limited(dir_.path() / (fits ? "fits.db" : "limited.db"),
                          {"--max-job-memory-bytes", std::to_string(limit)});
    HttpClient client(limited.port());
    const std::string part =
        client.Request("POST", "/api/v1/parts", kBox).Json()["id"];
    auto uploaded =
        client.Request("POST", "/api/v1/programs", zip.body, "application/zip");
    ASSERT_EQ(uploaded.status, 201) << uploaded.body;
    nlohmann::json limited_job = job;
    limited_job["part_id"] = part;
    limited_job["motion"]["program_id"] = uploaded.Json()["id"];
    auto s = client.Post("/api/v1/jobs", limited_job);
    if (fits) {
      EXPECT_EQ(s.status, 202) << s.body;
      if (s.status == 202) {
        client.Request(
            "POST",
            "/api/v1/jobs/" + s.Json()["id"].get<std::string>() + "/cancel");
      }
      continue;
    }
    ASSERT_EQ(s.status, 422) << s.body;
    EXPECT_NE(s.body.find("uploaded programs' import"), std::string::npos)
        << s.body;
    EXPECT_NE(s.body.find("--max-job-memory-bytes"), std::string::npos);
    EXPECT_EQ(s.Json()["estimate"]["program_import_bytes"].get<double>(),
              import);
    EXPECT_EQ(client.Get("/api/v1/jobs").Json()["items"].size(), 0u);
  }
}

// A VAL3 project written by hand (not the writer's): each scan line one
// movel from its start to its end, a lead-in and a lead-out, the handshake
// and the master's gate around each line. Its points are the line ends of a
// plan of the box's x+ wall (u 200–260, v 180–220 mm, 2 mm pitches), taken
// from that plan's val3.zip; the job scans on the programs' own points
// ("points": "program"): the A-scans lie on the lines within 0.01 mm, the
// sampling pitch apart along them, and the C-scan shows the wall's disc at
// its place within a pitch.
TEST_F(ProgramRoutes, AHandWrittenProjectScansOnItsOwnPoints) {
  const std::string part = client_
                               ->Request("POST", "/api/v1/parts", R"({
    "name": "PMMA box", "material": "pmma",
    "shape": {"type": "semi_enclosed_box", "length_mm": 520, "width_mm": 500,
              "height_mm": 400, "thickness_mm": 12},
    "defects": [{"type": "disc", "surface": "x+", "center_mm": [230, 200],
                 "diameter_mm": 8, "depth_mm": 6, "transmission": 0}]})")
                               .Json()["id"];
  nlohmann::json request =
      RasterScanJob(part, 200, 260, 180, 220, 2.0, 50, "fast");
  nlohmann::json plan = request;
  plan["mode"] = "plan";
  plan.erase("emulation");
  auto r = client_->Post("/api/v1/jobs", plan);
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string plan_id = r.Json()["id"];
  ASSERT_EQ(WaitForJob(*client_, plan_id, IsTerminal)["state"], "completed");
  const auto in = SaveVal3Zip(plan_id, "plan.zip");
  // Reads the plan's points (pScan) and runs (nRunFirst, nRunLast,
  // nRunLine), tool and dio links, and writes a project of its own.
  const std::string script = R"py(import sys, re, zipfile
a = zipfile.ZipFile(sys.argv[1])
b = zipfile.ZipFile(sys.argv[2], 'w', zipfile.ZIP_DEFLATED)
def datas(text):
    out = {}
    for m in re.finditer(r'<Data name="(\w+)"[^>]*>(.*?)</Data>', text, re.S):
        vals = {}
        for v in re.finditer(r'<Value ([^>]*)/>', m.group(2)):
            attrs = dict(re.findall(r'(\w+)="([^"]*)"', v.group(1)))
            vals[int(attrs.pop('key'))] = attrs
        out[m.group(1)] = vals
    return out
def value(key, attrs):
    return "   <Value key='%d' %s/>\n" % (
        key, ' '.join("%s='%s'" % kv for kv in attrs.items()))
for robot in ('master', 'slave'):
    d = datas(a.read('%s/%s.dtx' % (robot, robot)).decode())
    scan = d['pScan']
    ends = []
    for k in sorted(d['nRunLine']):
        if float(d['nRunLine'][k]['value']) >= 0:
            ends.append(scan[int(float(d['nRunFirst'][k]['value']))])
            ends.append(scan[int(float(d['nRunLast'][k]['value']))])
    lines = len(ends) // 2
    tvel = d['mScan'][0]['tvel']
    if robot == 'slave' and len(sys.argv) > 3:
        tvel = repr(float(tvel) * float(sys.argv[3]))
    dtx = ("<?xml version='1.0' encoding='utf-8'?>\n"
           "<Database xmlns='http://www.staubli.com/robotics/VAL3/Data/2' "
           "xmlns:xsi='http://www.w3.org/2001/XMLSchema-instance'>\n<Datas>\n")
    dtx += "  <Data name='tUT' xsi:type='array' type='tool' size='1'>\n"
    dtx += value(0, d['tProbe'][0]) + "  </Data>\n"
    dtx += ("  <Data name='mLine' xsi:type='array' type='mdesc' size='1'>\n"
            "   <Value key='0' accel='100' vel='100' decel='100' tvel='%s' "
            "rvel='30' blend='off' leave='0' reach='0'/>\n  </Data>\n" % tvel)
    dtx += ("  <Data name='mMove' xsi:type='array' type='mdesc' size='1'>\n"
            "   <Value key='0' accel='100' vel='20' decel='100' tvel='100' "
            "rvel='30' blend='off' leave='0' reach='0'/>\n  </Data>\n")
    dios = [('dReady', d['dReady'][0]), ('dPeer', d['dPeerReady'][0])]
    if robot == 'master':
        dios.append(('dGate', d['dLineStart'][0]))
    for name, attrs in dios:
        dtx += "  <Data name='%s' xsi:type='array' type='dio' size='1'>\n" % name
        dtx += value(0, attrs) + "  </Data>\n"
    dtx += "  <Data name='nLines' xsi:type='array' type='num' size='1'>\n"
    dtx += "   <Value key='0' value='%d'/>\n  </Data>\n" % lines
    for name, points in (('pIn', [scan[0]]), ('pOut', [scan[max(scan)]]),
                         ('pEnds', ends)):
        dtx += ("  <Data name='%s' xsi:type='array' type='pointRx' "
                "size='%d'>\n" % (name, len(points)))
        dtx += ''.join(value(k, p) for k, p in enumerate(points))
        dtx += "  </Data>\n"
    dtx += "</Datas>\n</Database>\n"
    gate_on = "    dGate = true\n" if robot == 'master' else ""
    gate_off = "    dGate = false\n" if robot == 'master' else ""
    code = ("begin\n"
            "  // one movel a line, from its start to its end\n"
            "  movej(pIn[0], tUT, mMove)\n"
            "  for i = 0 to nLines - 1\n"
            "    movel(pEnds[2 * i], tUT, mMove)\n"
            "    waitEndMove()\n"
            "    dReady = true\n"
            "    wait(dPeer == true)\n"
            "    dReady = false\n" + gate_on +
            "    wait(dPeer == false)\n"
            "    movel(pEnds[2 * i + 1], tUT, mLine)\n"
            "    waitEndMove()\n" + gate_off +
            "  endFor\n"
            "  movel(pOut[0], tUT, mMove)\n"
            "  waitEndMove()\n"
            "end\n")
    pgx = ("<?xml version='1.0' encoding='utf-8'?>\n"
           "<Programs xmlns='http://www.staubli.com/robotics/VAL3/Program/2' "
           "xmlns:xsi='http://www.w3.org/2001/XMLSchema-instance'>\n"
           "  <Program name='start' access='public'>\n"
           "    <Locals>\n"
           "      <Local name='i' type='num' xsi:type='array' size='1'/>\n"
           "    </Locals>\n"
           "    <Code><![CDATA[" + code + "]]></Code>\n"
           "  </Program>\n</Programs>\n")
    pjx = ("<?xml version='1.0' encoding='utf-8'?>\n"
           "<Project xmlns='http://www.staubli.com/robotics/VAL3/Project/3'>\n"
           "  <Parameters version='s7.11' stackSize='5000' "
           "millimeterUnit='true'/>\n"
           "  <Programs><Program file='start.pgx'/></Programs>\n"
           "  <Database><Data file='hand.dtx'/></Database>\n"
           "  <Libraries/>\n</Project>\n")
    b.writestr(robot + '/hand.pjx', pjx)
    b.writestr(robot + '/start.pgx', pgx)
    b.writestr(robot + '/hand.dtx', dtx)
b.close()
)py";
  // The project; with a factor, the slave's lines at that speed.
  const auto write = [&](const std::string& factor) {
    return RewriteZip("hand", script, in, factor);
  };
  const std::string hand = write("");
  auto up =
      client_->Request("POST", "/api/v1/programs", hand, "application/zip");
  ASSERT_EQ(up.status, 201) << up.body;
  EXPECT_EQ(up.Json()["agreement"]["ok"], true) << up.body;
  EXPECT_EQ(up.Json()["robots"]["master"]["gated_lines"], 21) << up.body;
  const std::string program = up.Json()["id"];
  // On the raster's points (the default), these programs are refused: they
  // do not hold the raster.
  nlohmann::json job = request;
  job["motion"] = {{"type", "val3"}, {"program_id", program}};
  r = client_->Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 202) << r.body;
  const auto refused = WaitForJob(*client_, r.Json()["id"], IsTerminal);
  EXPECT_EQ(refused["state"], "failed");
  EXPECT_NE(refused["error"]["detail"].get<std::string>().find(
                "the programs hold 44 points, the scan's raster 651"),
            std::string::npos)
      << refused.dump();
  job["motion"]["points"] = "program";
  r = client_->Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 202) << r.body;
  const std::string id = r.Json()["id"];
  const auto done = WaitForJob(*client_, id, IsTerminal);
  ASSERT_EQ(done["state"], "completed") << done.dump();
  EXPECT_EQ(client_->Get("/api/v1/jobs/" + id).Json()["request"]["motion"],
            job["motion"]);
  const auto report = client_->Get("/api/v1/jobs/" + id + "/report").Json();
  EXPECT_EQ(report["motion"]["own_points"], true);
  EXPECT_EQ(report["lines"], 21);
  const auto acq =
      client_->Get("/api/v1/jobs/" + id + "/artifacts/acquisition.json").Json();
  // 21 lines of 60 mm, a record every 2 mm from each line's start.
  EXPECT_EQ(acq["records_expected"], 21 * 31) << acq.dump();
  ASSERT_EQ(acq["records"], acq["records_expected"]) << acq.dump();
  EXPECT_EQ(report["motion"]["records_expected"], 21 * 31);
  // The cell's checks (collisions among them) ran at every trigger.
  EXPECT_EQ(report["motion"]["checked_triggers"], 21 * 31);
  // And the collisions on the moves between them: at least each move's end
  // (the lead-in, 20 line changes with their handshakes, the lead-out).
  EXPECT_GE(report["motion"]["checked_setpoints_between"], 2 * 21);
  EXPECT_EQ(report["feasible"], true);
  double worst_v = 0, worst_pitch = 0;
  nlohmann::json prev;
  for (int i = 0; i < 21 * 31; ++i) {
    const auto a =
        client_->Get("/api/v1/jobs/" + id + "/ascans/" + std::to_string(i))
            .Json();
    const double u = a["u_mm"], v = a["v_mm"];
    // On line round((v − 180) / 2), from u 200 to 260.
    const double line_v = 180 + 2 * std::round((v - 180) / 2);
    worst_v = std::max(worst_v, std::abs(v - line_v));
    EXPECT_GT(u, 200 - 0.01) << i;
    EXPECT_LT(u, 260 + 0.01) << i;
    if (i % 31 != 0) {
      worst_pitch =
          std::max(worst_pitch,
                   std::abs(std::abs(u - prev["u_mm"].get<double>()) - 2.0));
      EXPECT_NEAR(v, prev["v_mm"].get<double>(), 0.01) << i;
    } else {
      // A line starts at an end of the region.
      EXPECT_LT(std::min(std::abs(u - 200), std::abs(u - 260)), 0.01) << i;
    }
    prev = a;
  }
  EXPECT_LT(worst_v, 0.01);
  EXPECT_LT(worst_pitch, 0.01);
  const auto found = client_->Get("/api/v1/jobs/" + id + "/indications");
  ASSERT_EQ(found.status, 200) << found.body;
  const auto items = found.Json()["items"];
  ASSERT_EQ(items.size(), 1u) << found.body;
  EXPECT_NEAR(items[0]["center_mm"][0].get<double>(), 230, 2.0);
  EXPECT_NEAR(items[0]["center_mm"][1].get<double>(), 200, 2.0);
  // The slave's lines at 0.9 × the master's speed: the probes are coaxial
  // at every target but leave each other's axis along the lines; the job
  // fails at the first gated setpoint off the axis, naming its point, the
  // slave, its file and line.
  auto slow = client_->Request("POST", "/api/v1/programs", write("0.9"),
                               "application/zip");
  ASSERT_EQ(slow.status, 201) << slow.body;
  job["motion"]["program_id"] = slow.Json()["id"];
  r = client_->Post("/api/v1/jobs", job);
  ASSERT_EQ(r.status, 202) << r.body;
  const auto failed = WaitForJob(*client_, r.Json()["id"], IsTerminal);
  ASSERT_EQ(failed["state"], "failed") << failed.dump();
  EXPECT_EQ(failed["error"]["stage"], "cell");
  EXPECT_EQ(failed["error"]["robot"], "slave");
  const std::string detail = failed["error"]["detail"];
  EXPECT_NE(detail.find("(slave/start.pgx:"), std::string::npos) << detail;
  EXPECT_NE(detail.find("s of its execution"), std::string::npos) << detail;
  EXPECT_NE(detail.find("off the master's axis"), std::string::npos) << detail;
  std::cout << "slower slave: " << detail << "\n";
  // The figures of docs/programs.md.
  std::cout << "own points: records " << acq["records"] << ", setpoints "
            << report["motion"]["setpoints"] << ", duration "
            << report["motion"]["duration_s"] << " s, worst |v - line| "
            << worst_v << " mm, worst |du - pitch| " << worst_pitch
            << " mm, disc at " << items[0]["center_mm"] << "\n";
}

}  // namespace
}  // namespace utcell::testing
