#include "server/jobs/program_motion.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>
#include <string_view>
#include <utility>

#include "api/problem.h"
#include "api/program_zip.h"
#include "engine/programs/val3_path.h"
#include "engine/programs/val3_reader.h"
#include "engine/programs/val3_targets.h"
#include "engine/programs/val3_writer.h"
#include "server/jobs/pipeline.h"
#include "storage/program_repository.h"

namespace utcell::jobs {
namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::string Fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

}  // namespace

ProgramMotion::ProgramMotion(storage::Database& db,
                             const std::string& program_id,
                             const cell::CellModel& cell)
    : cell_(cell) {
  std::optional<storage::ProgramRecord> record =
      storage::ProgramRepository(db).Get(program_id, /*with_zip=*/true);
  if (!record || !record->zip) {
    throw StageError("planning",
                     "the uploaded programs '" + program_id + "' are gone");
  }
  const std::string_view zip(reinterpret_cast<const char*>(record->zip->data()),
                             record->zip->size());
  try {
    const auto files = api::ExtractProgramZip(zip);
    record->zip.reset();
    const api::ProgramPair pair = api::ReadProgramPair(files);
    const programs::Val3Path path[2] = {programs::PathOf(pair.master),
                                        programs::PathOf(pair.slave)};
    if (const auto d =
            programs::ComparePaths(pair.master, path[0], pair.slave, path[1])) {
      throw StageError("planning", "the two programs disagree at " + d->reason,
                       {{"point", d->point}});
    }
    const programs::Val3ReadApplication* app[2] = {&pair.master, &pair.slave};
    std::vector<bool> rises;  // the master's, per point
    const kinematics::OpwModel* model[2] = {&cell.master, &cell.slave};
    for (int a = 0; a < 2; ++a) {
      if (a == 1) {
        // The lines: a point on a line after one off it, or one after which
        // the master raises an output (the gate rising at a line's first
        // point, right after the line before ended there).
        line_of_.assign(on_line_.size(), -1);
        int line = -1;
        for (std::size_t i = 0; i < on_line_.size(); ++i) {
          if (!on_line_[i]) continue;
          if (i == 0 || !on_line_[i - 1] || rises[i]) ++line;
          line_of_[i] = line;
        }
        lines_ = static_cast<std::size_t>(line + 1);
      }
      const std::vector<kinematics::Joints> q =
          programs::JointTargets(*model[a], *app[a], path[a]);
      files_[a] = app[a]->files;
      // Per move: a waitEndMove or a wait after it (before the next move),
      // and a wait (the handshake).
      std::vector<char> stop_after(q.size(), 0), sync_after(q.size(), 0);
      // An output raised after it (before the next move): where a line
      // starts when the move is on a line (the gate rises there).
      std::vector<char> raise_after(q.size(), 0);
      {
        std::size_t moves = 0;
        for (const programs::Val3Step& st : app[a]->steps) {
          using K = programs::Val3Step::Kind;
          if (st.kind == K::kMoveJ || st.kind == K::kMoveL) {
            ++moves;
          } else if (moves > 0 &&
                     (st.kind == K::kWaitEndMove || st.kind == K::kWaitDio)) {
            stop_after[moves - 1] = 1;
            if (st.kind == K::kWaitDio) sync_after[moves - 1] = 1;
          } else if (moves > 0 && st.kind == K::kSetDio && st.value) {
            raise_after[moves - 1] = 1;
          }
        }
      }
      std::map<std::pair<std::string_view, std::uint32_t>, std::uint16_t>
          tool_index;
      // Consecutive moves to the same point are one point of the plan (the
      // exported programs' movej to pScan[0], then its movel).
      const programs::Val3Step* prev = nullptr;
      for (std::size_t k = 0; k < q.size(); ++k) {
        const programs::Val3Step* s = path[a].moves[k];
        const programs::Val3Mdesc& md =
            app[a]->data.mdescs.at(std::string(s->mdesc))[s->mdesc_index];
        const hw::MoveDescriptor mdesc{
            .accel = md.accel_pct / 100.0,
            .vel = md.vel_pct / 100.0,
            .decel = md.decel_pct / 100.0,
            .tvel_mm_per_s = md.tvel_mm_per_s,
            .rvel_deg_per_s = md.rvel_deg_per_s,
            .blend = md.blend == "off"     ? hw::BlendKind::kOff
                     : md.blend == "joint" ? hw::BlendKind::kJoint
                                           : hw::BlendKind::kCartesian,
            .leave_mm = md.leave_mm,
            .reach_mm = md.reach_mm};
        if (prev && prev->array == s->array && prev->index == s->index &&
            prev->joint_target == s->joint_target) {
          if (a == 0 && !path[0].on_line.empty() && path[0].on_line[k])
            on_line_.back() = true;
          if (a == 0 && raise_after[k]) rises.back() = true;
          // The later move leaves the point: its mdesc.
          mdesc_[a].back() = mdesc;
          if (stop_after[k]) stop_[a].back() = true;
          if (sync_after[k] &&
              (sync_[a].empty() || sync_[a].back() != q_[a].size() - 1))
            sync_[a].push_back(q_[a].size() - 1);
          prev = s;
          continue;
        }
        prev = s;
        q_[a].push_back(q[k]);
        mdesc_[a].push_back(mdesc);
        stop_[a].push_back(stop_after[k] != 0);
        if (sync_after[k]) sync_[a].push_back(q_[a].size() - 1);
        where_[a].push_back({s->file, s->line});
        linear_[a].push_back(s->kind == programs::Val3Step::Kind::kMoveL);
        const auto key = std::make_pair(s->tool, s->tool_index);
        auto t = tool_index.find(key);
        if (t == tool_index.end()) {
          if (tools_[a].size() >= 65535)
            throw StageError("planning", "more than 65535 tools");
          t = tool_index
                  .emplace(key, static_cast<std::uint16_t>(tools_[a].size()))
                  .first;
          tools_[a].push_back(programs::IsometryOf(
              app[a]->data.tools.at(std::string(s->tool))[s->tool_index].pose));
        }
        tool_of_[a].push_back(t->second);
        if (a == 0) {
          on_line_.push_back(!path[0].on_line.empty() && path[0].on_line[k]);
          rises.push_back(raise_after[k] != 0);
        }
      }
    }
  } catch (const programs::Val3Error& e) {
    throw StageError(
        "planning", e.what(),
        {{"file", e.file()}, {"line", e.line()}, {"construct", e.construct()}});
  } catch (const api::ApiError& e) {
    throw StageError("planning", e.detail(), e.members());
  }
  if (q_[0].size() != q_[1].size()) {
    // ComparePaths saw as many moves: a repeated point on one arm only.
    throw StageError("planning", "the master's programs reach " +
                                     std::to_string(q_[0].size()) +
                                     " points, the slave's " +
                                     std::to_string(q_[1].size()));
  }
}

std::string ProgramMotion::Where(int arm, std::size_t i) const {
  const Place& p = where_[arm][i];
  return (p.file < files_[arm].size() ? files_[arm][p.file] : "?") + ":" +
         std::to_string(p.line);
}

void ProgramMotion::CheckPlan(const std::vector<bool>& triggers) const {
  if (triggers.size() != points()) {
    const std::size_t at = std::min(triggers.size(), points());
    throw StageError("planning",
                     "the programs hold " + std::to_string(points()) +
                         " points, the scan's raster " +
                         std::to_string(triggers.size()) +
                         " (first unmatched point " + std::to_string(at) +
                         (at < points() ? ", " + Where(0, at) : std::string()) +
                         "); upload the programs of this raster",
                     {{"point", at}});
  }
  for (std::size_t i = 0; i < points(); ++i) {
    if (triggers[i] != on_line_[i]) {
      throw StageError(
          "planning",
          "point " + std::to_string(i) + " (" + Where(0, i) + "): the raster " +
              (triggers[i] ? "acquires there but the master's program does "
                             "not gate it"
                           : "does not acquire there but the master's "
                             "program gates it") +
              " (the lines differ)",
          {{"point", i}});
    }
  }
}

void ProgramMotion::Apply(std::span<cell::PairedPoint> block,
                          std::size_t first) const {
  const kinematics::OpwModel* model[2] = {&cell_.master, &cell_.slave};
  for (std::size_t k = 0; k < block.size(); ++k) {
    const std::size_t i = first + k;
    cell::RobotPoint* arm[2] = {&block[k].master, &block[k].slave};
    for (int a = 0; a < 2; ++a) {
      const kinematics::Joints& q = q_[a].at(i);
      if (arm[a]->solved) {
        // Where the pairing puts the flange: the probes coaxial, each at its
        // water path from the wall.
        const Eigen::Isometry3d want =
            kinematics::ForwardKinematics(*model[a], arm[a]->q);
        const Eigen::Isometry3d got =
            kinematics::ForwardKinematics(*model[a], q);
        const double mm = (want.translation() - got.translation()).norm();
        const double deg =
            Eigen::AngleAxisd(want.linear().transpose() * got.linear())
                .angle() *
            kDegPerRad;
        if (mm > kProgramPoseToleranceMm || deg > kProgramPoseToleranceDeg) {
          throw StageError(
              "cell",
              "point " + std::to_string(i) + " (" + Where(a, i) + "): the " +
                  (a == 0 ? "master" : "slave") + "'s flange is " + Fmt(mm) +
                  " mm and " + Fmt(deg) +
                  " deg from where the scan pairs the probes (coaxial at the "
                  "water paths; tolerance " +
                  Fmt(kProgramPoseToleranceMm) + " mm, " +
                  Fmt(kProgramPoseToleranceDeg) + " deg)",
              {{"point", i}, {"robot", a == 0 ? "master" : "slave"}});
        }
      }
      arm[a]->q = q;
      arm[a]->config = kinematics::ConfigurationOf(*model[a], q);
      arm[a]->solved = true;
      arm[a]->reachable = true;
    }
  }
}

Eigen::Isometry3d ProgramMotion::ToolInW(int a, std::size_t i,
                                         const kinematics::Joints& q,
                                         double positioner_rad) const {
  const kinematics::OpwModel& model = a == 0 ? cell_.master : cell_.slave;
  const Eigen::Isometry3d& X_CB = a == 0 ? cell_.X_CM : cell_.X_CS;
  return cell::PartPlacement(cell_, positioner_rad).inverse() * X_CB *
         kinematics::ForwardKinematics(model, q) * tools_[a][tool_of_[a][i]];
}

void ProgramMotion::CheckCoaxial(const Eigen::Isometry3d& X_WM,
                                 const Eigen::Isometry3d& X_WS,
                                 std::size_t point,
                                 const std::string& what) const {
  // The master's beam leaves along its tool's +Z, the slave's along its
  // −Z... both probes face each other on one axis (cell::ProbePoses).
  const Eigen::Vector3d axis = X_WM.linear().col(2);
  const Eigen::Vector3d d = X_WS.translation() - X_WM.translation();
  const double off_mm = (d - d.dot(axis) * axis).norm();
  const double deg =
      std::acos(std::clamp(-axis.dot(X_WS.linear().col(2)), -1.0, 1.0)) *
      kDegPerRad;
  if (off_mm > kProgramPoseToleranceMm || deg > kProgramPoseToleranceDeg) {
    throw StageError(
        "cell",
        "point " + std::to_string(point) + " (" + Where(1, point) + ")" + what +
            ": the slave's probe is " + Fmt(off_mm) +
            " mm off the master's axis and " + Fmt(deg) +
            " deg from facing it (the probes must be coaxial; tolerance " +
            Fmt(kProgramPoseToleranceMm) + " mm, " +
            Fmt(kProgramPoseToleranceDeg) + " deg)",
        {{"point", point}, {"robot", "slave"}});
  }
}

void ProgramMotion::FrameAt(const parts::Surface& surface,
                            const Eigen::Isometry3d& X_WM,
                            cell::ScanPoint* point) const {
  const parts::SurfaceProjection proj = surface.Project(X_WM.translation());
  const parts::SurfacePoint sp = surface.Evaluate(proj.u_mm, proj.v_mm);
  Eigen::Vector3d x = X_WM.linear().col(0);
  x -= x.dot(sp.n_W) * sp.n_W;
  if (x.norm() < 1e-9) x = sp.du_W;
  x.normalize();
  point->X_WP = Eigen::Isometry3d::Identity();
  point->X_WP.linear().col(0) = x;
  point->X_WP.linear().col(1) = sp.n_W.cross(x);
  point->X_WP.linear().col(2) = sp.n_W;
  point->X_WP.translation() = sp.p_W;
  point->thickness_mm = surface.wall_thickness_mm();
  point->u_mm = proj.u_mm;
  point->v_mm = proj.v_mm;
}

cell::PairedPoint ProgramMotion::AtSetpoint(
    const parts::Surface& surface, double positioner_rad,
    const hw::ExecutedWaypoint& w) const {
  const kinematics::OpwModel* model[2] = {&cell_.master, &cell_.slave};
  cell::PairedPoint pp;
  pp.positioner_rad = positioner_rad;
  cell::RobotPoint* arm[2] = {&pp.master, &pp.slave};
  const kinematics::Joints* q[2] = {&w.q_master, &w.q_slave};
  for (int a = 0; a < 2; ++a) {
    arm[a]->q = *q[a];
    arm[a]->config = kinematics::ConfigurationOf(*model[a], arm[a]->q);
    arm[a]->solved = true;
    arm[a]->reachable = true;
  }
  FrameAt(surface, ToolInW(0, w.move, w.q_master, positioner_rad), &pp.point);
  pp.point.line = line_of_.at(w.move);
  return pp;
}

void ProgramMotion::OwnPoints(const parts::Surface& surface,
                              double positioner_rad, double water_path_mm,
                              std::size_t first,
                              std::span<cell::PairedPoint> out) const {
  const kinematics::OpwModel* model[2] = {&cell_.master, &cell_.slave};
  const double t = surface.wall_thickness_mm();
  for (std::size_t k = 0; k < out.size(); ++k) {
    const std::size_t i = first + k;
    cell::PairedPoint& pp = out[k];
    pp = cell::PairedPoint{};
    pp.positioner_rad = positioner_rad;
    cell::RobotPoint* arm[2] = {&pp.master, &pp.slave};
    for (int a = 0; a < 2; ++a) {
      arm[a]->q = q_[a].at(i);
      arm[a]->config = kinematics::ConfigurationOf(*model[a], arm[a]->q);
      arm[a]->solved = true;
      arm[a]->reachable = true;
    }
    const Eigen::Isometry3d X_WM = ToolInW(0, i, pp.master.q, positioner_rad);
    const Eigen::Isometry3d X_WS = ToolInW(1, i, pp.slave.q, positioner_rad);
    FrameAt(surface, X_WM, &pp.point);
    const Eigen::Vector3d& p_W = pp.point.X_WP.translation();
    pp.point.line = line_of_[i];
    if (line_of_[i] < 0) continue;
    CheckCoaxial(X_WM, X_WS, i, "");
    // Each probe at its water path: the slave outside the scanned surface,
    // the master inside the wall behind it.
    const double z[2] = {(X_WM.translation() - p_W).norm() - t,
                         (X_WS.translation() - p_W).norm()};
    for (int a = 0; a < 2; ++a) {
      if (std::abs(z[a] - water_path_mm) > kProgramPoseToleranceMm) {
        throw StageError(
            "cell",
            "point " + std::to_string(i) + " (" + Where(a, i) + "): the " +
                (a == 0 ? "master" : "slave") + "'s probe is " + Fmt(z[a]) +
                " mm from the wall, the scan's water path is " +
                Fmt(water_path_mm) + " mm (tolerance " +
                Fmt(kProgramPoseToleranceMm) + " mm)",
            {{"point", i}, {"robot", a == 0 ? "master" : "slave"}});
      }
    }
  }
}

std::uint64_t ProgramMotion::MarkRecords(hw::ExecutedPrograms& x,
                                         double increment_mm,
                                         double positioner_rad) const {
  x.own_points = true;
  // The line of a waypoint as hw::ExecutedPointSource gives it: a target's
  // or a departure's its own, a setpoint's along a move between two targets
  // of one line that line, a hold's none. The board's gate is high on a
  // segment between two waypoints of one line (hw::SegmentLineOutput).
  const auto line_of = [&](const hw::ExecutedWaypoint& w) -> int {
    const std::size_t j = w.move;
    switch (w.kind) {
      case hw::WaypointKind::kMoving:
        return j > 0 && line_of_[j - 1] >= 0 && line_of_[j - 1] == line_of_[j]
                   ? line_of_[j]
                   : -1;
      case hw::WaypointKind::kTarget:
      case hw::WaypointKind::kDeparture:
        return line_of_[j];
      case hw::WaypointKind::kHold:
        return -1;
    }
    return -1;
  };
  std::uint64_t expected = 0;
  auto& w = x.waypoints;
  std::size_t i = 0;
  while (i + 1 < w.size()) {
    const int line = line_of(w[i]);
    if (line < 0 || line_of(w[i + 1]) != line) {
      ++i;
      continue;
    }
    // A gated run, waypoints i … last: the board triggers at its first
    // waypoint, then at each increment of the master TCP's path, the last
    // due within half an increment of its end.
    std::size_t last = i + 1;
    while (last + 1 < w.size() && line_of(w[last + 1]) == line) ++last;
    std::vector<double> s(last - i + 1, 0.0);
    Eigen::Vector3d prev = Eigen::Vector3d::Zero();
    for (std::size_t k = i; k <= last; ++k) {
      const Eigen::Isometry3d X_WM =
          ToolInW(0, w[k].move, w[k].q_master, positioner_rad);
      CheckCoaxial(X_WM, ToolInW(1, w[k].move, w[k].q_slave, positioner_rad),
                   w[k].move, " at " + Fmt(w[k].t_s) + " s of its execution");
      if (k > i) s[k - i] = s[k - i - 1] + (X_WM.translation() - prev).norm();
      prev = X_WM.translation();
    }
    const double length = s.back();
    const auto count =
        static_cast<std::uint64_t>(std::floor(length / increment_mm + 0.5)) + 1;
    std::size_t at = 0;
    for (std::uint64_t k = 0; k < count; ++k) {
      const double due =
          std::min(static_cast<double>(k) * increment_mm, length);
      while (at + 1 < s.size() && s[at] < due) ++at;
      hw::ExecutedWaypoint& r = w[i + at];
      if (r.records < 255) ++r.records;
    }
    expected += count;
    i = last;
  }
  return expected;
}

hw::ExecutedPrograms ProgramMotion::Execute(double cycle_s,
                                            double accel_mm_per_s2) const {
  const kinematics::OpwModel* model[2] = {&cell_.master, &cell_.slave};
  hw::ArmProgram arm[2];
  for (int a = 0; a < 2; ++a) {
    arm[a].model = *model[a];
    arm[a].sync_after = sync_[a];
    arm[a].moves.resize(points());
    for (std::size_t i = 0; i < points(); ++i) {
      hw::ProgramMove& m = arm[a].moves[i];
      m.linear = linear_[a][i];
      m.q = q_[a][i];
      m.X_FT = tools_[a][tool_of_[a][i]];
      m.X_BT = kinematics::ForwardKinematics(*model[a], m.q) * m.X_FT;
      m.mdesc = mdesc_[a][i];
      m.stop = stop_[a][i];
    }
  }
  try {
    return hw::ExecutePrograms(
        arm[0], arm[1],
        {.cycle_s = cycle_s, .accel_mm_per_s2 = accel_mm_per_s2});
  } catch (const utcell::Infeasible& e) {
    throw StageError("cell",
                     std::string("the programs' VAL3 motion: ") + e.what(),
                     {{"robot", e.field()}});
  } catch (const utcell::InvalidArgument& e) {
    throw StageError("planning",
                     std::string("the programs' VAL3 motion: ") + e.what());
  }
}

}  // namespace utcell::jobs
