#include "engine/programs/val3_path.h"

#include <algorithm>
#include <map>
#include <set>
#include <string_view>
#include <utility>

namespace utcell::programs {
namespace {

using Kind = Val3Step::Kind;
using Output = std::pair<std::string_view, std::uint32_t>;

}  // namespace

Val3Path PathOf(const Val3ReadApplication& app) {
  Val3Path path;
  // The gates: outputs high while a move is issued.
  std::set<Output> high, gates;
  for (const Val3Step& s : app.steps) {
    if (s.kind == Kind::kSetDio) {
      if (s.value) {
        high.insert({s.dio, s.dio_index});
      } else {
        high.erase({s.dio, s.dio_index});
      }
    } else if (s.kind == Kind::kMoveJ || s.kind == Kind::kMoveL) {
      gates.insert(high.begin(), high.end());
    }
  }
  std::set<Output> gate_high;
  for (const Val3Step& s : app.steps) {
    switch (s.kind) {
      case Kind::kMoveJ:
      case Kind::kMoveL:
        path.moves.push_back(&s);
        if (!gates.empty()) path.on_line.push_back(!gate_high.empty());
        break;
      case Kind::kWaitDio:
        if (s.value) path.sync_at.push_back(path.moves.size());
        break;
      case Kind::kSetDio: {
        const Output o{s.dio, s.dio_index};
        if (!gates.contains(o)) break;
        if (s.value && gate_high.empty()) {
          // The line starts at the point reached when the gate rises.
          if (!path.on_line.empty()) path.on_line.back() = true;
          ++path.lines;
        }
        if (s.value) {
          gate_high.insert(o);
        } else {
          gate_high.erase(o);
        }
        break;
      }
      case Kind::kWaitEndMove:
        break;
    }
  }
  return path;
}

std::optional<Val3Disagreement> ComparePaths(const Val3ReadApplication& master,
                                             const Val3Path& m,
                                             const Val3ReadApplication& slave,
                                             const Val3Path& s) {
  auto where = [](const Val3ReadApplication& app, const Val3Path& p,
                  std::size_t k) {
    if (k < p.moves.size()) return app.Where(*p.moves[k]);
    return std::string("the end of ") + app.name + "'s run";
  };
  std::optional<Val3Disagreement> first;
  auto found = [&](std::size_t point, std::string reason) {
    if (!first || point < first->point) first = {point, std::move(reason)};
  };
  const std::size_t n = std::min(m.moves.size(), s.moves.size());
  for (std::size_t k = 0; k < n; ++k) {
    if (m.moves[k]->kind != s.moves[k]->kind) {
      found(k, "point " + std::to_string(k) + ": the master moves by " +
                   (m.moves[k]->kind == Kind::kMoveL ? "movel" : "movej") +
                   " (" + where(master, m, k) + "), the slave by " +
                   (s.moves[k]->kind == Kind::kMoveL ? "movel" : "movej") +
                   " (" + where(slave, s, k) + ")");
      break;
    }
  }
  if (m.moves.size() != s.moves.size()) {
    found(n, "point " + std::to_string(n) + ": the master has " +
                 std::to_string(m.moves.size()) + " points, the slave " +
                 std::to_string(s.moves.size()) + " (" + where(master, m, n) +
                 ", " + where(slave, s, n) + ")");
  }
  const std::size_t h = std::min(m.sync_at.size(), s.sync_at.size());
  for (std::size_t k = 0; k < h; ++k) {
    if (m.sync_at[k] != s.sync_at[k]) {
      const std::size_t at = std::min(m.sync_at[k], s.sync_at[k]);
      const std::size_t p = at == 0 ? 0 : at - 1;
      found(p, "point " + std::to_string(p) + ": handshake " +
                   std::to_string(k) + " of the master is at its point " +
                   std::to_string(m.sync_at[k] == 0 ? 0 : m.sync_at[k] - 1) +
                   ", the slave's at its point " +
                   std::to_string(s.sync_at[k] == 0 ? 0 : s.sync_at[k] - 1) +
                   " (the lines differ: " + where(master, m, p) + ", " +
                   where(slave, s, p) + ")");
      break;
    }
  }
  if (m.sync_at.size() != s.sync_at.size()) {
    const auto& longer = m.sync_at.size() > s.sync_at.size() ? m : s;
    const std::size_t at = longer.sync_at[h];
    const std::size_t p = at == 0 ? 0 : at - 1;
    found(p, "point " + std::to_string(p) + ": the master synchronises " +
                 std::to_string(m.sync_at.size()) + " times, the slave " +
                 std::to_string(s.sync_at.size()) + " (different line counts)");
  }
  return first;
}

}  // namespace utcell::programs
