#include "engine/planning/estimate.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>

#include "engine/parts/shapes.h"

namespace utcell::planning {
namespace {

double PlannedPathLength(const RasterPath& p) {
  double length = 0;
  for (std::size_t i = 1; i < p.points.size(); ++i) {
    const RasterPoint& a = p.points[i - 1];
    const RasterPoint& b = p.points[i];
    length += std::sqrt((a.x_mm - b.x_mm) * (a.x_mm - b.x_mm) +
                        (a.y_mm - b.y_mm) * (a.y_mm - b.y_mm) +
                        (a.z_mm - b.z_mm) * (a.z_mm - b.z_mm));
  }
  return length;
}

RasterSpec Spec(UvRegion r, double step, double sampling, ScanAxis axis,
                RasterPattern pattern) {
  RasterSpec s;
  s.region_mm = r;
  s.step_pitch_mm = step;
  s.sampling_pitch_mm = sampling;
  s.scan_axis = axis;
  s.pattern = pattern;
  return s;
}

TEST(Estimate, AgreesWithThePlan) {
  const auto box = parts::MakeSurfaces(parts::PaperBox());
  const auto tube = parts::MakeSurfaces(parts::PaperTube());
  const double c = std::numbers::pi * 250;
  struct Case {
    const parts::Surface* s;
    RasterSpec spec;
  };
  const Case cases[] = {
      {box[1].get(), Spec({150, 350, 150, 250}, 10, 0.75, ScanAxis::kU,
                          RasterPattern::kZigzag)},
      {box[1].get(),
       Spec({150, 350, 150, 250}, 7, 3, ScanAxis::kV, RasterPattern::kOneWay)},
      {tube[0].get(),
       Spec({600, 850, 0, c}, 5, 2, ScanAxis::kU, RasterPattern::kZigzag)},
      {tube[0].get(),
       Spec({600, 850, 0, c}, 5, 2, ScanAxis::kV, RasterPattern::kZigzag)},
      {tube[0].get(),
       Spec({600, 850, 10, 300}, 5, 2, ScanAxis::kV, RasterPattern::kOneWay)},
  };
  for (const Case& k : cases) {
    const RasterPath p = PlanRaster(*k.s, k.spec);
    const RasterEstimate e = EstimateRaster(*k.s, k.spec, 50, {50, 20});
    EXPECT_EQ(e.points, static_cast<std::int64_t>(p.points.size()));
    EXPECT_EQ(e.lines, static_cast<std::int64_t>(p.lines.size()));
    // The estimate measures lines by arc length, the plan's polyline by chords:
    // on the tube's circumference (R = 125 mm, 2 mm spacing) a chord is short
    // by h³/(24 R²) ≈ 2e-5 mm per point.
    const double chord = PlannedPathLength(p);
    EXPECT_GE(e.path_length_mm, chord - 1e-6);
    EXPECT_NEAR(e.path_length_mm, chord, 1e-6 + 2e-5 * chord);
    EXPECT_NEAR(e.cell_time_s, e.path_length_mm / 50, 1e-12);
    EXPECT_EQ(e.samples_per_ascan, 1000);
    EXPECT_EQ(e.ascan_bytes, 2000 * e.points);
  }
}

TEST(Estimate, PaperBoxScanFigures) {
  const auto box = parts::MakeSurfaces(parts::PaperBox());
  const RasterSpec s = Spec({150, 350, 150, 250}, 0.5, 0.5, ScanAxis::kU,
                            RasterPattern::kZigzag);
  const RasterEstimate e = EstimateRaster(*box[1], s, 50, {50, 20});
  EXPECT_EQ(e.points, 80'601);
  // 201 lines of 200 mm and 200 moves of 0.5 mm.
  EXPECT_NEAR(e.path_length_mm, 201 * 200 + 200 * 0.5, 1e-6);
  EXPECT_NEAR(e.cell_time_s, 806.0, 1e-6);
  EXPECT_EQ(e.ascan_bytes, 80'601LL * 1000 * 2);
}

TEST(Estimate, LeadsAreCountedSeparately) {
  const auto box = parts::MakeSurfaces(parts::PaperBox());
  RasterSpec s =
      Spec({0, 10, 0, 2}, 1, 1, ScanAxis::kU, RasterPattern::kOneWay);
  s.lead_in_mm = 2.5;
  s.lead_out_mm = 1;
  const RasterEstimate e = EstimateRaster(*box[2], s, 10, {50, 20});
  EXPECT_EQ(e.points, 33);
  EXPECT_EQ(e.lead_points, 12);
  EXPECT_NEAR(e.scan_length_mm, 30, 1e-12);
}

TEST(Estimate, LimitsThrowWithTheEstimate) {
  RasterEstimate e;
  e.points = 100;
  e.ascan_bytes = 1000;
  EXPECT_NO_THROW(CheckEstimate(e, {100, 1000}));
  try {
    CheckEstimate(e, {99, 1000});
    FAIL();
  } catch (const EstimateExceedsLimits& x) {
    EXPECT_EQ(x.field(), "scan");
    EXPECT_EQ(x.estimate().points, 100);
  }
  try {
    CheckEstimate(e, {100, 999});
    FAIL();
  } catch (const InvalidArgument& x) {  // also catchable as InvalidArgument
    EXPECT_EQ(x.field(), "ultrasound");
  }
}

TEST(Estimate, BeyondTenMillionLinesIsEstimatedFromSampledLines) {
  const auto box = parts::MakeSurfaces(parts::PaperBox());
  const RasterSpec s = Spec({150, 350, 150, 250}, 1e-6, 1e-3, ScanAxis::kU,
                            RasterPattern::kZigzag);
  // ResolveRaster (the planner's) refuses it; the estimate does not.
  EXPECT_THROW(ResolveRaster(*box[1], s), InvalidArgument);
  const RasterEstimate e = EstimateRaster(*box[1], s, 50, {50, 20});
  EXPECT_FALSE(e.exact);
  // 10^8 + 1 lines (up to one lost to rounding) of 200'001 points.
  EXPECT_NEAR(e.lines, 1e8 + 1, 1.0);
  EXPECT_NEAR(e.points, e.lines * 200'001, 1.0);
  EXPECT_NEAR(e.scan_length_mm, e.lines * 200, 1e-3 * e.lines);
  EXPECT_NEAR(e.path_length_mm, e.scan_length_mm + 100, 1.0);
  EXPECT_EQ(e.ascan_bytes, 2000 * e.points);
  EXPECT_THROW(CheckEstimate(e, {}), EstimateExceedsLimits);
  // The exact path below the limit says so.
  EXPECT_TRUE(EstimateRaster(*box[1],
                             Spec({150, 350, 150, 250}, 1, 1, ScanAxis::kU,
                                  RasterPattern::kZigzag),
                             50, {50, 20})
                  .exact);
}

TEST(Estimate, AbsurdPitchesSaturateInsteadOfOverflowing) {
  const auto box = parts::MakeSurfaces(parts::PaperBox());
  for (double step : {1.0, 1e-300}) {
    const RasterSpec s = Spec({150, 350, 150, 250}, step, 1e-300, ScanAxis::kU,
                              RasterPattern::kOneWay);
    const RasterEstimate e = EstimateRaster(*box[1], s, 50, {50, 20});
    for (double x : {e.points, e.lines, e.scan_length_mm, e.path_length_mm,
                     e.cell_time_s, e.ascan_bytes}) {
      EXPECT_TRUE(std::isfinite(x)) << step;
    }
    // 101 lines of 2e302 points, or 1e302 lines of them: +inf saturated.
    EXPECT_GT(e.points, 2e304) << step;
    EXPECT_GT(e.ascan_bytes, 4e307) << step;
    if (step < 1) {
      EXPECT_EQ(e.points, std::numeric_limits<double>::max());
      EXPECT_EQ(e.ascan_bytes, std::numeric_limits<double>::max());
    }
    try {
      CheckEstimate(e, {});
      FAIL() << step;
    } catch (const EstimateExceedsLimits& x) {
      EXPECT_EQ(x.field(), "scan");
      EXPECT_THAT(std::string(x.what()), ::testing::HasSubstr("e+"));
    }
  }
}

TEST(Estimate, InvalidSettings) {
  const auto box = parts::MakeSurfaces(parts::PaperBox());
  const RasterSpec s =
      Spec({0, 10, 0, 2}, 1, 1, ScanAxis::kU, RasterPattern::kOneWay);
  EXPECT_THROW(EstimateRaster(*box[0], s, 0, {50, 20}), InvalidArgument);
  EXPECT_THROW(EstimateRaster(*box[0], s, 10, {NAN, 20}), InvalidArgument);
  EXPECT_THROW(EstimateRaster(*box[0], s, 10, {50, -1}), InvalidArgument);
}

}  // namespace
}  // namespace utcell::planning
