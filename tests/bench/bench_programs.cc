// Robot programs of the tube's size (issue 28): export (the writer's two
// VAL3 applications zipped with libzip, as GET …/programs/val3.zip does,
// into memory here) and import (POST /api/v1/programs's work without the
// SQLite insert: the zip's checks and extraction, the VAL3 reader on both
// applications), and the joints a scan job solves from them. A synthetic plan
// of 349 698 points, the tube's count (tests/bench/scan_tube.sh), in 500 lines
// with lead points, on the RX160, the master with the positioner's angles.
// And the programs' VAL3 motion at the 4 ms cycle (hw::ExecutePrograms) of a
// raster of the same count, 500 straight lines of 699 points 0.5 mm apart,
// each line stopped at its ends with a handshake at its start, as the export
// writes it. Counters: the zip's size and the peak resident memory of the
// iteration over the process's before it (VmHWM, reset through
// /proc/self/clear_refs).
#include <benchmark/benchmark.h>
#include <zip.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <string>

#include "api/program_zip.h"
#include "engine/kinematics/opw.h"
#include "engine/kinematics/staubli.h"
#include "engine/programs/val3_path.h"
#include "engine/programs/val3_targets.h"
#include "engine/programs/val3_writer.h"
#include "hw/program_execution.h"

namespace utcell {
namespace {

constexpr std::size_t kPoints = 349'698;
constexpr std::size_t kLines = 500;

long Kib(const char* field) {
  std::ifstream in("/proc/self/status");
  std::string line;
  const std::size_t n = std::strlen(field);
  while (std::getline(in, line)) {
    if (line.compare(0, n, field) == 0) return std::atol(line.c_str() + n + 1);
  }
  return 0;
}

void ResetPeak() { std::ofstream("/proc/self/clear_refs") << "5"; }

programs::Val3Application App(const std::string& role) {
  programs::Val3Application a;
  a.role = role;
  a.model = "RX160";
  a.job_id = "bench";
  a.part = "tube";
  a.cell = "preset";
  a.tool = {80, 0, 650, 0, 90, 0};
  a.points = kPoints;
  a.positioner = true;
  const std::size_t per_line = kPoints / kLines;
  for (std::size_t i = 0; i < kPoints; ++i) {
    const std::size_t k = i % per_line;
    const int line = k < 2 || k + 2 >= per_line || i / per_line >= kLines
                         ? -1
                         : static_cast<int>(i / per_line);
    if (a.runs.empty() || a.runs.back().line != line) {
      a.runs.push_back({i, i, line});
    } else {
      a.runs.back().last = i;
    }
  }
  return a;
}

void AddFile(zip_t* z, const std::string& name, std::string text) {
  void* copy = std::malloc(text.size() + 1);
  std::memcpy(copy, text.data(), text.size());
  zip_error_t e;
  zip_source_t* s = zip_source_buffer_create(copy, text.size(), 1, &e);
  if (zip_file_add(z, name.c_str(), s, ZIP_FL_ENC_RAW) < 0) std::abort();
}

// The two applications, zipped into memory.
std::string Export() {
  const kinematics::OpwModel model = kinematics::Rx160();
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* out = zip_source_buffer_create(nullptr, 0, 0, &error);
  zip_source_keep(out);
  zip_t* z = zip_open_from_source(out, ZIP_TRUNCATE, &error);
  for (const std::string role : {"master", "slave"}) {
    const programs::Val3Application a = App(role);
    std::string dtx;
    programs::Val3DataWriter w(a, [&](std::string_view s) { dtx.append(s); });
    w.Begin();
    for (std::size_t i = 0; i < kPoints; ++i) {
      const double t = static_cast<double>(i) / kPoints;
      kinematics::Joints q;
      q << 0.1 + 0.4 * t, 0.3 + 0.1 * t, 1.2 - 0.2 * t, -0.5, 0.6 + 0.1 * t,
          0.2 + 3 * t;
      w.Point(programs::Val3PoseOf(kinematics::ForwardKinematics(model, q) *
                                   programs::IsometryOf(a.tool)),
              programs::Val3ConfigOf(model, q));
    }
    if (w.has_axis()) {
      for (std::size_t i = 0; i < kPoints; ++i) w.Axis(0.001 * i);
    }
    w.End();
    AddFile(z, role + "/" + role + ".pjx", programs::Val3ProjectXml(a));
    AddFile(z, role + "/start.pgx", programs::Val3StartXml(a));
    AddFile(z, role + "/stop.pgx", programs::Val3StopXml(a));
    AddFile(z, role + "/scan.pgx", programs::Val3ScanXml(a));
    AddFile(z, role + "/" + role + ".dtx", std::move(dtx));
  }
  if (zip_close(z) != 0) std::abort();
  zip_source_open(out);
  zip_source_seek(out, 0, SEEK_END);
  const zip_int64_t size = zip_source_tell(out);
  zip_source_seek(out, 0, SEEK_SET);
  std::string bytes(static_cast<std::size_t>(size), '\0');
  zip_source_read(out, bytes.data(), static_cast<zip_uint64_t>(size));
  zip_source_close(out);
  zip_source_free(out);
  return bytes;
}

void BM_ExportVal3Tube(benchmark::State& state) {
  std::size_t bytes = 0;
  long peak = 0, before = 0;
  for (auto _ : state) {
    ResetPeak();
    before = Kib("VmRSS:");
    std::string zip = Export();
    bytes = zip.size();
    benchmark::DoNotOptimize(zip.data());
    peak = Kib("VmHWM:");
  }
  state.counters["zip_MB"] = static_cast<double>(bytes) / 1e6;
  state.counters["peak_over_start_MB"] =
      static_cast<double>(peak - before) / 1024.0;
}
BENCHMARK(BM_ExportVal3Tube)->Unit(benchmark::kSecond)->Iterations(1);

void BM_ImportVal3Tube(benchmark::State& state) {
  const std::string zip = Export();
  long peak = 0, before = 0, extracted_peak = 0;
  std::size_t steps = 0, step_bytes = 0, points = 0, extracted = 0;
  for (auto _ : state) {
    ResetPeak();
    before = Kib("VmRSS:");
    const auto files = api::ExtractProgramZip(zip);
    extracted_peak = Kib("VmHWM:");
    extracted = 0;
    for (const auto& [name, text] : files) extracted += text.size();
    const api::ProgramPair pair = api::ReadProgramPair(files);
    peak = Kib("VmHWM:");
    steps = points = step_bytes = 0;
    for (const programs::Val3ReadApplication* app :
         {&pair.master, &pair.slave}) {
      steps += app->steps.size();
      step_bytes += app->steps.capacity() * sizeof(programs::Val3Step);
      for (const auto& [name, array] : app->data.points)
        points += array.points.size();
    }
  }
  const double over = static_cast<double>(peak - before) * 1024.0;
  state.counters["zip_MB"] = static_cast<double>(zip.size()) / 1e6;
  state.counters["extracted_MB"] = static_cast<double>(extracted) / 1e6;
  state.counters["extraction_peak_MB"] =
      static_cast<double>(extracted_peak - before) / 1024.0;
  state.counters["steps"] = static_cast<double>(steps);
  state.counters["points"] = static_cast<double>(points);
  // What the job's estimate counts a step (the steps' vectors as read)
  // and a point: the peak less the extracted texts and the steps.
  state.counters["bytes_per_step"] =
      static_cast<double>(step_bytes) / static_cast<double>(steps);
  state.counters["bytes_per_point"] = (over - static_cast<double>(extracted) -
                                       static_cast<double>(step_bytes)) /
                                      static_cast<double>(points);
  state.counters["peak_over_start_MB"] = over / 1048576.0;
}
BENCHMARK(BM_ImportVal3Tube)->Unit(benchmark::kSecond)->Iterations(1);

// What a scan job with motion val3 adds: both arms' paths and every move's
// joints through the IK on its configuration (programs::JointTargets).
void BM_JointTargetsVal3Tube(benchmark::State& state) {
  const std::string zip = Export();
  const auto files = api::ExtractProgramZip(zip);
  const api::ProgramPair pair = api::ReadProgramPair(files);
  const kinematics::OpwModel model = kinematics::Rx160();
  std::size_t moves = 0;
  for (auto _ : state) {
    moves = 0;
    for (const programs::Val3ReadApplication* app :
         {&pair.master, &pair.slave}) {
      const programs::Val3Path path = programs::PathOf(*app);
      moves += programs::JointTargets(model, *app, path).size();
    }
  }
  state.counters["moves"] = static_cast<double>(moves);
}
BENCHMARK(BM_JointTargetsVal3Tube)->Unit(benchmark::kSecond)->Iterations(1);

// Both arms (RX160s with a 200 mm tool, the same raster in their bases) run
// 500 lines of 699 points 0.5 mm apart at 50 mm/s, each line's ends stopped
// (waitEndMove), a handshake at each line's start, Cartesian blends of
// 0.25 mm between the points; the line changes one 0.5 mm movel.
void BM_ExecuteVal3Tube(benchmark::State& state) {
  const kinematics::OpwModel model = kinematics::Rx160();
  kinematics::Joints q0;
  q0 << 0.1, 0.3, 1.4, -0.2, 0.7, 0.3;
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  X_FT.translation() = Eigen::Vector3d(0, 0, 200);
  const Eigen::Isometry3d X_BT0 =
      kinematics::ForwardKinematics(model, q0) * X_FT;
  const std::size_t per_line = kPoints / kLines;
  hw::ArmProgram arm{model, {}, {}};
  kinematics::SelectOptions opt;
  opt.config = kinematics::ConfigurationOf(model, q0);
  opt.wrist_hold_rad = 0;
  kinematics::IkSolutions ik;
  kinematics::Selection sel;
  kinematics::Joints prev = q0;
  const hw::MoveDescriptor scan{.tvel_mm_per_s = 50,
                                .blend = hw::BlendKind::kCartesian,
                                .leave_mm = 0.25,
                                .reach_mm = 0.25};
  for (std::size_t l = 0; l < kLines; ++l) {
    for (std::size_t k = 0; k < per_line; ++k) {
      const double along =
          0.5 * static_cast<double>(l % 2 ? per_line - 1 - k : k);
      hw::ProgramMove m;
      m.X_BT = X_BT0;
      m.X_BT.translation() += Eigen::Vector3d(0, along - 175, 0.5 * l - 125);
      m.X_FT = X_FT;
      if (!kinematics::InverseKinematicsNearest(model, m.X_BT * X_FT.inverse(),
                                                prev, opt, &ik, &sel))
        std::abort();
      m.q = prev = sel.q;
      m.mdesc = scan;
      m.stop = k == 0 || k + 1 == per_line;
      if (k == 0 && l > 0) arm.sync_after.push_back(arm.moves.size());
      arm.moves.push_back(m);
    }
  }
  std::size_t setpoints = 0;
  double duration = 0, off = 0;
  long peak = 0, before = 0;
  for (auto _ : state) {
    ResetPeak();
    before = Kib("VmRSS:");
    const hw::ExecutedPrograms x = hw::ExecutePrograms(arm, arm, {});
    setpoints = x.waypoints.size();
    duration = x.duration_s;
    off = x.max_line_off_mm;
    peak = Kib("VmHWM:");
  }
  state.counters["moves"] = static_cast<double>(2 * arm.moves.size());
  state.counters["setpoints"] = static_cast<double>(setpoints);
  state.counters["scan_s"] = duration;
  state.counters["max_line_off_um"] = 1000 * off;
  state.counters["peak_over_start_MB"] =
      static_cast<double>(peak - before) / 1024.0;
}
BENCHMARK(BM_ExecuteVal3Tube)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace utcell

BENCHMARK_MAIN();
