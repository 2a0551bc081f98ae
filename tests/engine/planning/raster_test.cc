#include "engine/planning/raster.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "engine/core/errors.h"
#include "engine/parts/mesh.h"
#include "engine/parts/shapes.h"

namespace utcell::planning {
namespace {

using parts::PaperBox;
using parts::PaperTube;
using parts::Surface;

std::shared_ptr<const Surface> BoxWall(const std::string& name) {
  for (auto s : parts::MakeSurfaces(PaperBox())) {
    if (s->name() == name) return s;
  }
  return nullptr;
}

std::shared_ptr<const Surface> Tube() {
  return parts::MakeSurfaces(PaperTube())[0];
}

RasterSpec Spec(UvRegion r, double step, double sampling,
                ScanAxis axis = ScanAxis::kU) {
  RasterSpec s;
  s.region_mm = r;
  s.step_pitch_mm = step;
  s.sampling_pitch_mm = sampling;
  s.scan_axis = axis;
  return s;
}

// Seed 000 §5.2: 200 × 100 mm of the box wall at 0.5 mm → 401 × 201 points. The
// paper recorded 78,658, 1,943 (2.4 %) fewer: its acquisition was triggered by
// position increments while the robots moved, so points where the arm
// accelerates and turns at the line ends (about 4.8 mm of each of the 201
// lines) produced no record; our plan lists every point of the region.
TEST(Raster, PaperBoxScanCount) {
  const RasterPath p =
      PlanRaster(*BoxWall("x+"), Spec({150, 350, 150, 250}, 0.5, 0.5));
  EXPECT_EQ(p.lines.size(), 201u);
  EXPECT_EQ(p.points.size(), 80'601u);
  EXPECT_EQ(p.scan_point_count(), 80'601u);
  EXPECT_NEAR(78'658.0 / 80'601.0, 0.976, 0.001);
  EXPECT_DOUBLE_EQ(p.points.front().u_mm, 150);
  EXPECT_DOUBLE_EQ(p.points[400].u_mm, 350);
  // Zig-zag: line 1 starts where line 0 ended in u.
  EXPECT_DOUBLE_EQ(p.points[401].u_mm, 350);
  EXPECT_DOUBLE_EQ(p.points[401].v_mm, 150.5);
  EXPECT_DOUBLE_EQ(p.points.back().v_mm, 250);
  EXPECT_DOUBLE_EQ(p.points[0].x_mm, 520);
  EXPECT_DOUBLE_EQ(p.points[0].tx, 1);
}

// Seed 000 §5.3: 349,211 records all round a 250 mm section at 0.75 mm. Lines
// along the axis: floor(250/0.75) + 1 = 334 points; all round π·250 mm is a
// closed loop: floor(785.40/0.75) = 1047 lines 0.75015 mm apart (no duplicate
// at the seam) → 349,698 points, 0.14 % above the paper's count.
TEST(Raster, PaperTubeScanAllRound) {
  const double c = std::numbers::pi * 250;
  const RasterPath p = PlanRaster(*Tube(), Spec({600, 850, 0, c}, 0.75, 0.75));
  EXPECT_EQ(p.lines.size(), 1047u);
  EXPECT_EQ(p.lines[0].scan_points, 334u);
  EXPECT_EQ(p.points.size(), 349'698u);
  EXPECT_NEAR(p.points.size() / 349'211.0, 1.0, 0.002);
  EXPECT_NEAR(p.step_pitch_mm, c / 1047, 1e-12);
  EXPECT_LT(p.lines.back().fixed_mm, c - 0.7);
  // Same count with lines around the circumference (closed loops).
  const RasterPath q =
      PlanRaster(*Tube(), Spec({600, 850, 0, c}, 0.75, 0.75, ScanAxis::kV));
  EXPECT_EQ(q.lines.size(), 334u);
  EXPECT_EQ(q.points.size(), 349'698u);
  // Consecutive points on a loop are one arc-length pitch apart on the surface:
  // chord = 2R sin(pitch / 2R).
  const RasterPoint& a = q.points[0];
  const RasterPoint& b = q.points[1];
  const double chord = std::hypot(a.x_mm - b.x_mm, a.y_mm - b.y_mm);
  const double pitch = c / 1047;
  EXPECT_NEAR(chord, 250 * std::sin(pitch / 250), 1e-9);
  EXPECT_NEAR(b.v_mm - a.v_mm, pitch, 1e-9);
}

// Seed 000 §4.1: a 100 × 200 mm zig-zag at 10 mm step, 0.75 mm sampling, "about
// 1360 points" logged. The whole region gives 11 × 267 = 2937 (lines along the
// 200 mm side) or 21 × 134 = 2814 (along the 100 mm side); the paper's figure
// is matched by ten 100 mm lines at 10 mm, i.e. a 100 × 90 mm region, 10 × 134
// = 1340 (1.5 % below "about 1360"). The seed gives no more detail of the
// region.
TEST(Raster, PaperBoxValidationRaster) {
  const auto wall = BoxWall("x+");
  EXPECT_EQ(
      PlanRaster(*wall, Spec({150, 350, 100, 200}, 10, 0.75)).points.size(),
      2937u);
  EXPECT_EQ(
      PlanRaster(*wall, Spec({150, 250, 100, 300}, 10, 0.75)).points.size(),
      2814u);
  const RasterPath p = PlanRaster(*wall, Spec({150, 250, 100, 190}, 10, 0.75));
  EXPECT_EQ(p.lines.size(), 10u);
  EXPECT_EQ(p.points.size(), 1340u);
  EXPECT_NEAR(p.points.size(), 1360, 0.02 * 1360);
  // 100/0.75 is not an integer: 134 points spread evenly, both ends kept.
  EXPECT_NEAR(p.lines[0].sampling_pitch_mm, 100.0 / 133, 1e-12);
  EXPECT_DOUBLE_EQ(p.points[133].u_mm, 250);
}

// Seed 000 §4.2: tube, 15 mm step, 2 mm sampling, 661 points logged "due to a
// smaller detection area". With lines along the axis over the 250 mm section of
// §5.3 (126 points each), five lines 15 mm apart (a 60 mm arc) give 630 points
// (4.7 % below 661); the seed does not state the region more closely.
TEST(Raster, PaperTubeValidationRaster) {
  const RasterPath p = PlanRaster(*Tube(), Spec({600, 850, 0, 60}, 15, 2));
  EXPECT_EQ(p.lines.size(), 5u);
  EXPECT_EQ(p.lines[0].scan_points, 126u);
  EXPECT_EQ(p.points.size(), 630u);
  EXPECT_NEAR(p.points.size(), 661, 0.05 * 661);
}

TEST(Raster, NonIntegerStepKeepsBothEnds) {
  const RasterPath p =
      PlanRaster(*BoxWall("x+"), Spec({0, 10, 0, 10}, 3, 4, ScanAxis::kV));
  // u extent 10 at step 3: floor(3.33) + 1 = 4 lines at 10/3.
  ASSERT_EQ(p.lines.size(), 4u);
  EXPECT_DOUBLE_EQ(p.lines[0].fixed_mm, 0);
  EXPECT_DOUBLE_EQ(p.lines[3].fixed_mm, 10);
  EXPECT_NEAR(p.step_pitch_mm, 10.0 / 3, 1e-12);
  EXPECT_EQ(p.lines[0].scan_points, 3u);  // v: floor(2.5) + 1
  EXPECT_DOUBLE_EQ(p.points[0].v_mm, 0);
  EXPECT_DOUBLE_EQ(p.points[2].v_mm, 10);
  // Zig-zag along v: the second line runs down.
  EXPECT_TRUE(p.lines[1].reversed);
  EXPECT_DOUBLE_EQ(p.points[3].v_mm, 10);
  // Exact multiples: 1e-9 guards against 0.3/0.1 = 2.9999999999999996.
  EXPECT_EQ(PointsOnLine(0.3, 0.1, false), 4);
  EXPECT_EQ(PointsOnLine(0.0, 0.1, false), 1);
  EXPECT_EQ(PointsOnLine(10, 3, true), 3);
}

TEST(Raster, OneWayAndLeads) {
  RasterSpec s = Spec({0, 10, 0, 2}, 1, 1);
  s.pattern = RasterPattern::kOneWay;
  s.lead_in_mm = 2.5;
  s.lead_out_mm = 1;
  const RasterPath p = PlanRaster(*BoxWall("y-"), s);
  ASSERT_EQ(p.lines.size(), 3u);
  // 11 triggering points + ceil(2.5) = 3 lead-in + 1 lead-out per line.
  EXPECT_EQ(p.lines[1].count, 15u);
  EXPECT_EQ(p.points.size(), 45u);
  EXPECT_EQ(p.scan_point_count(), 33u);
  const RasterPoint* line1 = &p.points[p.lines[1].first];
  EXPECT_FALSE(line1[0].trigger);
  EXPECT_FALSE(line1[2].trigger);
  EXPECT_TRUE(line1[3].trigger);
  EXPECT_FALSE(line1[14].trigger);
  // One-way: every line starts at u = 0; the lead-in is before it (x < 0 here:
  // the y- wall has u = x), straight along the line.
  EXPECT_DOUBLE_EQ(line1[3].x_mm, 0);
  EXPECT_DOUBLE_EQ(line1[0].x_mm, -3);
  EXPECT_DOUBLE_EQ(line1[0].u_mm, -3);
  EXPECT_DOUBLE_EQ(line1[14].x_mm, 11);
  EXPECT_DOUBLE_EQ(line1[0].z_mm, 1);
  EXPECT_EQ(line1[0].line, 1);
  // Zig-zag with leads: the lead-in of a reversed line comes from high u.
  s.pattern = RasterPattern::kZigzag;
  const RasterPath z = PlanRaster(*BoxWall("y-"), s);
  EXPECT_DOUBLE_EQ(z.points[z.lines[1].first].x_mm, 13);
}

// The reader gives PlanRaster's points bit for bit from the lines alone,
// holding two lines: in travel order (each line sampled once), backwards and
// jumping about; lead points, a zigzag and the tube's closed lines.
void ExpectReaderIsPlanRaster(const Surface& surface, const RasterSpec& spec) {
  const RasterPath whole = PlanRaster(surface, spec);
  const RasterPath lines = PlanRasterLines(surface, spec);
  EXPECT_TRUE(lines.points.empty());
  ASSERT_EQ(lines.lines.size(), whole.lines.size());
  RasterPointReader reader(surface, spec, lines);
  ASSERT_EQ(reader.size(), whole.points.size());
  const auto same = [&](std::size_t i) {
    const RasterPoint& a = reader[i];
    const RasterPoint& b = whole.points[i];
    return a.x_mm == b.x_mm && a.y_mm == b.y_mm && a.z_mm == b.z_mm &&
           a.tx == b.tx && a.ty == b.ty && a.tz == b.tz && a.u_mm == b.u_mm &&
           a.v_mm == b.v_mm && a.line == b.line && a.trigger == b.trigger;
  };
  for (std::size_t i = 0; i < reader.size(); ++i) ASSERT_TRUE(same(i)) << i;
  for (std::size_t i = reader.size(); i-- > 0;) ASSERT_TRUE(same(i)) << i;
  for (std::size_t k = 0, i = 0; k < 200;
       ++k, i = (i * 7919 + 13) % reader.size())
    ASSERT_TRUE(same(i)) << i;
  EXPECT_THROW(reader[reader.size()], std::out_of_range);
}

TEST(Raster, TheReaderGivesPlanRastersPointsALineAtATime) {
  RasterSpec s = Spec({0, 10, 0, 2}, 1, 0.5);
  s.lead_in_mm = 2.5;
  s.lead_out_mm = 1;
  ExpectReaderIsPlanRaster(*BoxWall("y-"), s);
  s.pattern = RasterPattern::kOneWay;
  ExpectReaderIsPlanRaster(*BoxWall("y-"), s);
  const auto tube = Tube();
  const parts::UvBounds b = tube->bounds();
  ExpectReaderIsPlanRaster(
      *tube, Spec({b.u_min_mm, b.u_min_mm + 20, b.v_min_mm, b.v_max_mm}, 2, 2,
                  ScanAxis::kV));
  ExpectReaderIsPlanRaster(
      *tube, Spec({b.u_min_mm, b.u_min_mm + 20, b.v_min_mm, b.v_max_mm}, 2, 2));
}

TEST(Raster, DefaultRegionIsTheWholeSurface) {
  RasterSpec s;
  s.step_pitch_mm = 50;
  s.sampling_pitch_mm = 100;
  const RasterPath p = PlanRaster(*BoxWall("bottom"), s);
  EXPECT_EQ(p.lines.size(), 11u);         // 500 / 50 + 1
  EXPECT_EQ(p.lines[0].scan_points, 6u);  // 520 / 100 → 5 + 1
}

TEST(Raster, RegionAndPitchValidation) {
  const auto wall = BoxWall("x+");
  const auto field = [&](RasterSpec s) {
    try {
      PlanRaster(*wall, s);
    } catch (const InvalidArgument& e) {
      return e.field();
    }
    return std::string("none");
  };
  EXPECT_EQ(field(Spec({-1, 10, 0, 10}, 1, 1)), "region_mm.u");
  EXPECT_EQ(field(Spec({0, 501, 0, 10}, 1, 1)), "region_mm.u");
  EXPECT_EQ(field(Spec({10, 5, 0, 10}, 1, 1)), "region_mm.u");
  EXPECT_EQ(field(Spec({0, 10, 0, 400.1}, 1, 1)), "region_mm.v");
  EXPECT_EQ(field(Spec({0, 10, NAN, 10}, 1, 1)), "region_mm.v");
  EXPECT_EQ(field(Spec({0, 10, 0, 10}, 0, 1)), "step_pitch_mm");
  EXPECT_EQ(field(Spec({0, 10, 0, 10}, 1, -1)), "sampling_pitch_mm");
  EXPECT_EQ(field(Spec({0, 500, 0, 400}, 1e-6, 1)), "step_pitch_mm");
  RasterSpec lead = Spec({0, 10, 0, 10}, 1, 1);
  lead.lead_in_mm = -1;
  EXPECT_EQ(field(lead), "lead_in_mm");
  EXPECT_EQ(field(Spec({0, 10 + 1e-10, 0, 10}, 1, 1)), "none");
  try {
    PlanRaster(*wall, Spec({0, 500, 0, 400}, 0.01, 0.01), 1'000'000);
    FAIL();
  } catch (const InvalidArgument& e) {
    EXPECT_EQ(e.field(), "sampling_pitch_mm");
  }
}

// A mesh raster: the tube's outer surface between -60° and +60° as an STL,
// 300 mm long. Lines across the arc are plane sections, sampled by arc length.
TEST(Raster, MeshPanelRasterIsEquallySpacedByArcLength) {
  parts::TriangleMesh m;
  const int nx = 10, na = 40;
  const double r = 125, half = std::numbers::pi / 3;
  for (int i = 0; i <= nx; ++i) {
    for (int j = 0; j <= na; ++j) {
      const double a = -half + 2 * half * j / na;
      m.vertices.emplace_back(r * std::cos(a), r * std::sin(a), 300.0 * i / nx);
    }
  }
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < na; ++j) {
      const int a = i * (na + 1) + j, b = a + na + 1;
      m.triangles.push_back({a, a + 1, b + 1});
      m.triangles.push_back({a, b + 1, b});
    }
  }
  const parts::MeshSurface s(parts::ParseStl(parts::EncodeStlBinary(m)), 25);
  RasterSpec spec;
  spec.scan_axis =
      std::abs(s.chart().e_u_W.z()) > 0.9 ? ScanAxis::kV : ScanAxis::kU;
  spec.step_pitch_mm = 25;
  spec.sampling_pitch_mm = 2;
  const RasterPath p = PlanRaster(s, spec);
  // Polygonal arc of 40 chords of 3° at R = 125 (float32 STL: 1e-4 mm).
  const double arc = 40 * 2 * r * std::sin(half / na);
  const std::size_t per_line =
      static_cast<std::size_t>(std::floor(arc / 2)) + 1;
  EXPECT_EQ(p.lines.size(), 13u);  // 300 / 25 + 1
  for (const RasterLine& line : p.lines) {
    EXPECT_NEAR(line.length_mm, arc, 1e-3);
    EXPECT_EQ(line.scan_points, per_line);
  }
  const RasterPoint* q = &p.points[p.lines[6].first];
  for (std::size_t k = 1; k < per_line; ++k) {
    const double chord =
        std::hypot(q[k].x_mm - q[k - 1].x_mm, q[k].y_mm - q[k - 1].y_mm);
    EXPECT_NEAR(chord, p.lines[6].sampling_pitch_mm, 0.01);
    EXPECT_NEAR(q[k].z_mm, q[0].z_mm, 1e-3);
    // Normals stay radial (outward) on the section.
    const double radial = (q[k].tx * q[k].x_mm + q[k].ty * q[k].y_mm) /
                          std::hypot(q[k].x_mm, q[k].y_mm);
    EXPECT_GT(radial, std::cos(0.03));
  }
}

}  // namespace
}  // namespace utcell::planning
