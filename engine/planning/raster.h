#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/parts/surface.h"

namespace utcell::planning {

using parts::ScanAxis;

enum class RasterPattern {
  kZigzag,  // boustrophedon: every other line is travelled backwards
  kOneWay,  // every line in +scan direction, returning between lines
};

/// A (u, v) rectangle of a surface, mm.
struct UvRegion {
  double u_min_mm = 0.0;
  double u_max_mm = 0.0;
  double v_min_mm = 0.0;
  double v_max_mm = 0.0;
};

/// What to scan. Lines run along `scan_axis` and are `step_pitch_mm` apart;
/// points are `sampling_pitch_mm` apart by arc length along each line. Both
/// ends of the region are included on both axes: an extent E at pitch p gives
/// n = floor(E/p + 1e-9) + 1 lines (or points), spread evenly, so when E/p is
/// not an integer the actual pitch is E/(n-1), slightly above p (by less than
/// p/(n-1)); the ends are never dropped nor is an extra short gap added. A
/// periodic direction covered all round (the tube's v from 0 to π·OD) is a
/// closed loop: n = floor(E/p + 1e-9) with actual pitch E/n and no duplicate at
/// the seam. Lead-in/lead-out add non-triggering points before/after each line,
/// straight along the line's end tangent, at the line's actual sampling pitch.
struct RasterSpec {
  std::optional<UvRegion> region_mm;  // default: the surface's whole bounds
  RasterPattern pattern = RasterPattern::kZigzag;
  ScanAxis scan_axis = ScanAxis::kU;
  double step_pitch_mm = 1.0;
  double sampling_pitch_mm = 1.0;
  double lead_in_mm = 0.0;
  double lead_out_mm = 0.0;
};

/// A CAM-like raster point in the part frame W: position (mm) and the outward
/// unit surface normal [tx, ty, tz] — the [x, y, z, tx, ty, tz] rows of seed
/// 000 §3 that the post-processing consumes — with its line and (u, v).
struct RasterPoint {
  double x_mm, y_mm, z_mm;
  double tx, ty, tz;
  double u_mm, v_mm;
  std::int32_t line;
  bool trigger;  // false on lead-in/lead-out points: no A-scan there
};

/// One line of the plan: points [first, first + count) in travel order.
struct RasterLine {
  double fixed_mm = 0.0;  // the other parameter (v when scanning along u)
  std::size_t first = 0;
  std::size_t count = 0;         // including lead points
  std::size_t scan_points = 0;   // triggering points
  double sampling_pitch_mm = 0;  // actual arc-length spacing on this line
  double length_mm = 0.0;        // arc length of the triggering part
  bool reversed = false;         // travelled towards decreasing scan parameter
};

struct RasterPath {
  ScanAxis scan_axis = ScanAxis::kU;
  UvRegion region_mm;
  double step_pitch_mm = 0.0;  // actual spacing of the lines in (u, v)
  std::vector<RasterPoint> points;
  std::vector<RasterLine> lines;
  std::size_t scan_point_count() const;
};

/// The resolved line layout of a spec on a surface, shared by the planner and
/// the estimator (O(1) memory).
struct RasterLayout {
  UvRegion region_mm;
  ScanAxis scan_axis = ScanAxis::kU;
  std::int64_t line_count = 0;
  double step_pitch_mm = 0.0;  // actual
  double fixed_from_mm = 0.0;  // the other parameter of the first/last line
  double fixed_to_mm = 0.0;
  bool steps_closed = false;  // lines go all round a periodic step axis
  double scan_from_mm = 0.0;  // scan parameter range of every line
  double scan_to_mm = 0.0;
  bool lines_closed = false;  // each line is a closed loop (periodic scan axis)
  /// The line count in doubles: equal to line_count when that is set; the only
  /// count of a layout from ResolveRasterUnlimited with more than 10^7 lines.
  double line_count_d = 0.0;
  double LineFixed(std::int64_t k) const;
};

/// Validates the spec against the surface and resolves the lines. Throws
/// InvalidArgument: "step_pitch_mm" / "sampling_pitch_mm" (not finite > 0, or
/// more than 10^7 lines), "lead_in_mm" / "lead_out_mm" (negative, not finite),
/// "region_mm.u" / "region_mm.v" (min > max, not finite, or outside the surface
/// bounds by more than 1e-9 mm).
RasterLayout ResolveRaster(const parts::Surface& surface,
                           const RasterSpec& spec);

/// Like ResolveRaster without the 10^7-line limit, for estimates of rasters
/// too fine to plan: past the limit, line_count is 0, step_pitch_mm is the
/// spec's and line_count_d (possibly +inf) is the count. Never allocates.
RasterLayout ResolveRasterUnlimited(const parts::Surface& surface,
                                    const RasterSpec& spec);

/// PointsOnLine in doubles, for any positive length and pitch (no overflow).
double PointsOnLineD(double length_mm, double pitch_mm, bool closed);

/// Point count on a line of arc length `length_mm` (see RasterSpec).
std::int64_t PointsOnLine(double length_mm, double pitch_mm, bool closed);

/// Plans the raster: points in W on the surface, in travel order, one
/// allocation for the result (the point count is computed first). Throws like
/// ResolveRaster, and InvalidArgument("sampling_pitch_mm") when the plan would
/// exceed max_points points (lead points included); surfaces may throw from
/// SampleLine (a mesh line that misses the mesh: "region_mm").
RasterPath PlanRaster(const parts::Surface& surface, const RasterSpec& spec,
                      std::int64_t max_points = 20'000'000);

/// PlanRaster's lines without their points (`points` stays empty): O(lines)
/// memory. Throws as PlanRaster.
RasterPath PlanRasterLines(const parts::Surface& surface,
                           const RasterSpec& spec,
                           std::int64_t max_points = 20'000'000);

/// The points of a raster planned by PlanRasterLines, PlanRaster's bit for
/// bit, sampled a line at a time: a point of neither of the two lines held
/// samples its line in place of the one used less recently. Reading in
/// travel order samples each line once and holds two lines' points, however
/// many the raster has. `surface` must outlive the reader.
class RasterPointReader {
 public:
  /// `lines` from PlanRasterLines(surface, spec). Throws as ResolveRaster.
  RasterPointReader(const parts::Surface& surface, const RasterSpec& spec,
                    const RasterPath& lines);
  std::size_t size() const { return size_; }
  /// Point i (valid until the next call). Throws std::out_of_range past the
  /// end, and what the surface's SampleLine throws.
  const RasterPoint& operator[](std::size_t i);

 private:
  struct Held {
    std::int64_t line = -1;
    std::vector<RasterPoint> points;
  };
  const parts::Surface& surface_;
  RasterSpec spec_;
  RasterLayout layout_;
  std::vector<RasterLine> lines_;
  std::size_t size_ = 0;
  Held held_[2];
  int next_ = 0;
  std::vector<parts::LineSample> samples_;
};

}  // namespace utcell::planning
