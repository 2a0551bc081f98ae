#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "api/context.h"
#include "api/scan_json.h"
#include "engine/cell/cell.h"
#include "engine/cell/pairing.h"
#include "engine/parts/part.h"
#include "engine/planning/estimate.h"
#include "engine/planning/raster.h"
#include "server/pipeline.h"

namespace utcell::server {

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
/// "through_transmission").
struct ScanPlan {
  std::shared_ptr<const parts::Part> part;
  const parts::Surface* surface = nullptr;  ///< owned by part
  api::ScanRequest scan;
  /// The raster's lines (PlanRasterLines): its points are read a line at a
  /// time while the point frames are built, never held together (the paired
  /// trajectory holds their (u, v, line) and frames).
  planning::RasterPath raster;
  /// Per plan point whether the board triggers there (RasterPoint::trigger:
  /// false on lead-in and lead-out points).
  std::vector<bool> triggers;
  /// The raster point halfway along the path: where the acoustic model takes
  /// the wall's entry point and normal.
  planning::RasterPoint mid_point{};
  cell::CellModel cell;
  cell::DualTrajectory dual;
  double water_path_mm = 0.0;  ///< both sides
};

/// The planning and cell stages of a raster scan job: raster, post-processing,
/// pairing and IK, cell checks; stores "trajectory.bin" and "report.json".
/// Throws StageError("cell") when a check fails (the report is stored first),
/// Stopped on a stop request. With `report_progress` the plan's points are
/// the job's progress (plan jobs; a scan job counts records instead). With
/// `defer_checkpoint` the commit of trajectory.bin does not checkpoint the
/// WAL: the caller has it done on another thread (a scan job, while it sets
/// up the cell; storage::CheckpointOnThread).
ScanPlan PlanRasterScan(JobContext& context, bool report_progress,
                        bool defer_checkpoint = false);

/// The "trajectory.bin" of a planned raster scan: the bytes
/// api::EncodeTrajectory gives for its StoredTrajectory (per point the line,
/// (u, v), the point frame, the positioner angle; per robot the flange-tool
/// pose, the joints and the tool in W), written straight from the plan with
/// one allocation of the exact size instead of a per-point copy first.
/// `meta` is the stored trajectory's "meta". Never throws but bad_alloc.
std::string EncodeScanTrajectory(const ScanPlan& plan,
                                 const nlohmann::json& meta);

/// Receives the bytes of a trajectory piece by piece, in order.
using TrajectorySink = std::function<void(std::string_view piece)>;
/// The size of EncodeScanTrajectory(plan, meta) (bytes), without encoding.
size_t ScanTrajectorySize(const ScanPlan& plan, const nlohmann::json& meta);
/// EncodeScanTrajectory's bytes handed to `sink` in pieces of
/// `piece_bytes` to piece_bytes + 96 bytes (the header may make the first
/// one longer; the last may be shorter), for a store that takes a blob in
/// pieces (memory: one piece, not the whole blob). Returns the byte count
/// (ScanTrajectorySize). Throws what the sink throws.
size_t WriteScanTrajectory(const ScanPlan& plan, const nlohmann::json& meta,
                           const TrajectorySink& sink,
                           size_t piece_bytes = size_t{1} << 20);

/// The "cell" and "ultrasound" blocks of a raster job request.
void ValidateCellAndUltrasound(api::Validator& v);
/// The water path of the request on each side (mm): a number, or "optimal" =
/// the beam model's last on-axis maximum for the job's probe in water (seed
/// 000 §5.1: 58–70 mm for 2.25 MHz, 12.7 mm).
double WaterPathMm(const nlohmann::json& request);
/// The server's job limits as the planner's estimate limits.
planning::EstimateLimits ScanLimits(const api::ApiContext& context);

}  // namespace utcell::server
