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
    const kinematics::OpwModel* model[2] = {&cell.master, &cell.slave};
    for (int a = 0; a < 2; ++a) {
      const std::vector<kinematics::Joints> q =
          programs::JointTargets(*model[a], *app[a], path[a]);
      files_[a] = app[a]->files;
      std::map<std::pair<std::string_view, std::uint32_t>, std::uint16_t>
          tool_index;
      // Consecutive moves to the same point are one point of the plan (the
      // exported programs' movej to pScan[0], then its movel).
      const programs::Val3Step* prev = nullptr;
      for (std::size_t k = 0; k < q.size(); ++k) {
        const programs::Val3Step* s = path[a].moves[k];
        if (prev && prev->array == s->array && prev->index == s->index &&
            prev->joint_target == s->joint_target) {
          if (a == 0 && !path[0].on_line.empty() && path[0].on_line[k])
            on_line_.back() = true;
          prev = s;
          continue;
        }
        prev = s;
        q_[a].push_back(q[k]);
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
      if (i > 0 && linear_[a][i]) {
        // VAL3's movel: the TCP on the straight line from the previous
        // point; the controllers: the joints linear between the two.
        const Eigen::Isometry3d& X_FT = tools_[a][tool_of_[a][i]];
        const kinematics::Joints& q0 = q_[a][i - 1];
        const Eigen::Vector3d p0 =
            (kinematics::ForwardKinematics(*model[a], q0) * X_FT).translation();
        const Eigen::Vector3d p1 =
            (kinematics::ForwardKinematics(*model[a], q) * X_FT).translation();
        const kinematics::Joints half = 0.5 * (q0 + q);
        const double off =
            ((kinematics::ForwardKinematics(*model[a], half) * X_FT)
                 .translation() -
             0.5 * (p0 + p1))
                .norm();
        max_movel_off_mm_ = std::max(max_movel_off_mm_, off);
        if (off > kProgramPoseToleranceMm) {
          throw StageError(
              "cell",
              "point " + std::to_string(i) + " (" + Where(a, i) + "): the " +
                  (a == 0 ? "master" : "slave") +
                  "'s movel from the point before is " + Fmt(off) +
                  " mm off its straight line halfway when the controllers "
                  "interpolate its joints (tolerance " +
                  Fmt(kProgramPoseToleranceMm) +
                  " mm): the points are too far apart for this emulation",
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

}  // namespace utcell::jobs
