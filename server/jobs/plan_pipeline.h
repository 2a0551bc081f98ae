#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "api/context.h"
#include "api/job_spec.h"
#include "api/scan_json.h"
#include "engine/cell/cell.h"
#include "engine/cell/checks.h"
#include "engine/cell/pairing.h"
#include "engine/parts/part.h"
#include "engine/planning/estimate.h"
#include "engine/planning/raster.h"
#include "hw/cell_plan.h"
#include "hw/program_execution.h"
#include "server/jobs/estimates.h"
#include "server/jobs/pipeline.h"
#include "server/jobs/spill_file.h"
#include "storage/trajectory_writer.h"

namespace utcell::jobs {

/// Mode "plan": the raster on the part's surface (the CAM step), the
/// X-axis-constraint post-processing, and the dual-robot cell (pairing, IK,
/// checks). Its results are the artifacts "trajectory.bin" (GET /trajectory)
/// and "report.json" (GET /report); a plan that fails a cell check ends
/// `failed` with the report's first violation as its error, the report still
/// stored.
class PlanPipeline : public Pipeline {
 public:
  void Run(JobContext& context) override;
};

/// Validation and estimate of a plan job: part, scan and cell blocks, limits.
api::JobMode PlanJobMode();

/// What planning a raster scan yields (modes "plan" and
/// "through_transmission"). The paired trajectory is not part of it: it is
/// computed a block of points at a time and stored as trajectory.bin, from
/// which the scan reads it back.
struct ScanPlan {
  std::shared_ptr<const parts::Part> part;
  const parts::Surface* surface = nullptr;  ///< owned by part
  /// The job's spec as far as planning goes (a scan job's emulation and
  /// imaging are not needed here).
  api::PlanJobSpec spec;
  /// The raster's lines (PlanRasterLines): its points are read a line at a
  /// time while the point frames are built, never held together.
  planning::RasterPath raster;
  /// The plan's point count (the raster's, lead points included).
  std::size_t points = 0;
  /// Per plan point whether the board triggers there (RasterPoint::trigger:
  /// false on lead-in and lead-out points).
  std::vector<bool> triggers;
  /// The raster point halfway along the path: where the acoustic model takes
  /// the wall's entry point and normal.
  planning::RasterPoint mid_point{};
  cell::CellModel cell;
  double water_path_mm = 0.0;  ///< both sides
  /// What hw::CheckCellPlan threw for the plan's points, for the scan stage
  /// to rethrow (null: the controllers can run them). A plan that fails a
  /// cell check never gets there.
  std::exception_ptr motion_error;
  /// The master's path per mm of surface path over the plan's points
  /// (hw::MasterPathPerSurfaceMm of the stored points, fed them as they were
  /// planned) when the planning computed it (on two cores), else null.
  std::shared_ptr<const hw::MasterPathRatio> master_path;
  /// A scan on uploaded programs: the programs executed with VAL3's motion
  /// (ProgramMotion::Execute), the setpoints the controllers stream; null
  /// for a raster's.
  std::shared_ptr<const hw::ExecutedPrograms> executed;
};

/// The planning and cell stages of a raster scan job: raster, post-processing,
/// pairing and IK, cell checks; stores "trajectory.bin" and "report.json".
/// Two passes over the raster's points: the first post-processes them for
/// what the pairing takes from the whole path (cell::PathPairing), the
/// second post-processes them again and pairs, solves, checks and encodes
/// them `block_points` at a time, the encoding going to a spill file
/// (server/jobs/spill_file.h) that is copied into the database at the end.
/// Throws StageError("cell") when a check fails (the report is stored first),
/// Stopped on a stop request (looked at after each block). With
/// `report_progress` the plan's points are the job's progress (plan jobs; a
/// scan job counts records instead). With `defer_checkpoint` the commit of
/// trajectory.bin does not checkpoint the WAL: the caller has it done on
/// another thread (a scan job, while it sets up the cell;
/// storage::CheckpointOnThread). With `overlap` and two cores the second
/// pass's post-processing, pairing and encoding of a block run beside the
/// checks of the block before (the same results; `false`: one after the
/// other, as on one core). With `motion_program_id` (a scan job's "motion"
/// of type val3) the paired points take the joints of those uploaded
/// programs once they are found to hold the raster's points
/// (server/jobs/program_motion.h); with `motion_own_points` the plan's
/// points are the programs' own targets instead of the raster's (the raster
/// giving only its pitches and region's normal: docs/programs.md).
ScanPlan PlanRasterScan(JobContext& context, const api::PlanJobSpec& spec,
                        bool report_progress, bool defer_checkpoint = false,
                        std::size_t block_points = kPlanBlockPoints,
                        bool overlap = true,
                        const std::string& motion_program_id = {},
                        bool motion_own_points = false);

/// A cell check's violation and a robot's statistics as report.json gives
/// them (angles in degrees, 1-based joints).
nlohmann::json ViolationJson(const cell::Violation& v);
nlohmann::json StatsJson(const cell::RobotStats& s);

/// The water path of the spec on each side (mm): its number, or for
/// "optimal" the beam model's last on-axis maximum for the job's probe in
/// water (seed 000 §5.1: 58–70 mm for 2.25 MHz, 12.7 mm).
double WaterPathMm(const api::UltrasoundSpec& ultrasound);
/// The sampling pitch the planner actually used along the lines (the median
/// over lines; each line spreads its points evenly, at or slightly above the
/// requested pitch): the position board's trigger increment on the surface.
double ActualSamplingPitchMm(const ScanPlan& plan);

}  // namespace utcell::jobs
