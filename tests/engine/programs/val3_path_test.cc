#include "engine/programs/val3_path.h"

#include <gtest/gtest.h>

#include <map>
#include <string>
#include <vector>

#include "engine/programs/val3_reader.h"
#include "engine/programs/val3_writer.h"

namespace utcell::programs {
namespace {

// The writer's application of `role` over runs of the given lines (−1 off a
// line), its points all the same pose (the path does not look at them).
std::map<std::string, std::string> Files(const std::string& role,
                                         const std::vector<int>& lines) {
  Val3Application a;
  a.role = role;
  a.model = "RX160";
  a.tool = {0, 0, 100, 0, 0, 0};
  a.points = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (a.runs.empty() || a.runs.back().line != lines[i]) {
      a.runs.push_back({i, i, lines[i]});
    } else {
      a.runs.back().last = i;
    }
  }
  std::string dtx;
  Val3DataWriter w(a, [&](std::string_view s) { dtx.append(s); });
  w.Begin();
  for (std::size_t i = 0; i < lines.size(); ++i) w.Point({1000, 0, 500}, {});
  w.End();
  return {{role + ".pjx", Val3ProjectXml(a)},
          {"start.pgx", Val3StartXml(a)},
          {"stop.pgx", Val3StopXml(a)},
          {"scan.pgx", Val3ScanXml(a)},
          {role + ".dtx", dtx}};
}

Val3ReadApplication Read(const std::map<std::string, std::string>& files,
                         const std::string& role) {
  return ReadVal3Application(
      [&](const std::string& n) -> std::optional<std::string_view> {
        const auto it = files.find(n);
        if (it == files.end()) return std::nullopt;
        return std::string_view(it->second);
      },
      role + ".pjx", role + "/");
}

const std::vector<int> kLines = {-1, -1, 0, 0, 0, -1, 1, 1, 1, 1, -1, 2, 2, -1};

TEST(Val3Path, TheWritersMasterGatesItsLinesAndBothSynchroniseAtLineStarts) {
  const auto mf = Files("master", kLines);
  const auto sf = Files("slave", kLines);
  const Val3ReadApplication master = Read(mf, "master");
  const Val3ReadApplication slave = Read(sf, "slave");
  const Val3Path m = PathOf(master);
  const Val3Path s = PathOf(slave);
  ASSERT_EQ(m.moves.size(), kLines.size() + 1);  // the movej to pScan[0]
  EXPECT_EQ(m.moves[0]->kind, Val3Step::Kind::kMoveJ);
  EXPECT_EQ(m.lines, 3u);
  ASSERT_EQ(m.on_line.size(), m.moves.size());
  for (std::size_t i = 0; i < kLines.size(); ++i)
    EXPECT_EQ(m.on_line[i + 1], kLines[i] >= 0) << i;
  EXPECT_FALSE(m.on_line[0]);
  // The slave has no gate; both wait for the other at each line's start.
  EXPECT_TRUE(s.on_line.empty());
  EXPECT_EQ(s.lines, 0u);
  EXPECT_EQ(m.sync_at, (std::vector<std::size_t>{4, 8, 13}));  // moves issued
  EXPECT_EQ(s.sync_at, m.sync_at);
  EXPECT_EQ(ComparePaths(master, m, slave, s), std::nullopt);
}

// A movel blends into the next move once one is queued (mScan's leave), so
// an arm must settle where the master's gate ends: each arm waits for the
// end of its motion after a line's last point, before it moves on, and
// after no other point of a line.
TEST(Val3Path, BothArmsSettleAtTheLastPointOfEachLineOnly) {
  for (const char* role : {"master", "slave"}) {
    const auto files = Files(role, kLines);
    const Val3ReadApplication app = Read(files, role);
    // Per move: whether the run waits for the end of motion before the
    // next move is issued.
    std::vector<bool> settles;
    for (const Val3Step& s : app.steps) {
      if (s.kind == Val3Step::Kind::kMoveJ ||
          s.kind == Val3Step::Kind::kMoveL) {
        settles.push_back(false);
      } else if (s.kind == Val3Step::Kind::kWaitEndMove && !settles.empty()) {
        settles.back() = true;
      }
    }
    ASSERT_EQ(settles.size(), kLines.size() + 1) << role;
    for (std::size_t i = 0; i < kLines.size(); ++i) {
      if (kLines[i] < 0) continue;
      const bool first = i == 0 || kLines[i - 1] != kLines[i];
      const bool last = i + 1 == kLines.size() || kLines[i + 1] != kLines[i];
      // Move i + 1 reaches point i (move 0 is the movej to pScan[0]).
      EXPECT_EQ(settles[i + 1], first || last) << role << " point " << i;
    }
  }
}

TEST(Val3Path, DisagreementsNameTheFirstPoint) {
  const Val3ReadApplication master = Read(Files("master", kLines), "master");
  const Val3Path m = PathOf(master);
  {
    // The slave's second line starts a point later.
    std::vector<int> l = kLines;
    l[6] = -1;
    const auto sf = Files("slave", l);
    const Val3ReadApplication slave = Read(sf, "slave");
    const auto d = ComparePaths(master, m, slave, PathOf(slave));
    ASSERT_TRUE(d);
    EXPECT_EQ(d->point, 7u);
    EXPECT_NE(d->reason.find("handshake 1"), std::string::npos) << d->reason;
    EXPECT_NE(d->reason.find("master/scan.pgx:"), std::string::npos);
  }
  {
    // One line fewer, one point fewer.
    std::vector<int> l(kLines.begin(), kLines.end() - 4);
    l.push_back(-1);
    const auto sf = Files("slave", l);
    const Val3ReadApplication slave = Read(sf, "slave");
    const auto d = ComparePaths(master, m, slave, PathOf(slave));
    ASSERT_TRUE(d);
    EXPECT_EQ(d->point, 12u) << d->reason;
    EXPECT_NE(d->reason.find("points"), std::string::npos) << d->reason;
  }
}

}  // namespace
}  // namespace utcell::programs
