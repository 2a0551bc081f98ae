#pragma once

// A planned raster scan's points read back from the job's trajectory.bin
// (trajectory_writer.h writes it), a window of points at a time: the
// cell's motion without the paired trajectory, which the planner never holds
// whole.

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "engine/cell/cell.h"
#include "hw/motion.h"
#include "hw/streamed_program.h"
#include "storage/database.h"
#include "storage/trajectory_file.h"

namespace utcell::storage {

/// The plan's points as the cell reads them, and the positioner's angle at
/// the first.
struct StoredTrajectoryPoints {
  std::shared_ptr<hw::PointSource> source;
  double first_positioner_rad = 0.0;
};

/// The `points` points of the job's trajectory.bin in the database at
/// `db_path`, read a batch at a time through a read-only connection of their
/// own (the acquisition loop reads while the sink's thread writes through
/// the job's connection), each batch opening the blob afresh so that no read
/// transaction stays open between batches (one would keep the WAL from being
/// checkpointed for the whole scan). A point acquires only where `triggers`
/// (one a point) says so. Throws TrajectoryError when the job has no
/// trajectory.bin, it does not hold those points with the positioner and
/// both arms, or the triggers do not match; the source's Read throws it too
/// when reading fails or the blob changed.
StoredTrajectoryPoints ReadStoredTrajectory(const std::string& db_path,
                                            const std::string& job_id,
                                            const cell::CellModel& cell,
                                            std::size_t points,
                                            std::vector<bool> triggers);

/// The cell motion of a planned raster scan read back from the job's stored
/// trajectory.bin (ScanTrajectoryEncoder) a window of points at a time:
/// hw::MotionFromCellPlan of the plan it was written from, bit for bit,
/// without the paired trajectory, which the planner never holds whole.
/// Checks nothing of the points: the planner ran hw::CheckCellPlanPoints on
/// them (ScanPlan::motion_error). Throws
/// TrajectoryError when the job has no trajectory.bin or it does not
/// hold `points` points with the positioner angles and the master's and the
/// slave's joints, and Error when reading fails.
hw::PlannedMotion MotionFromStoredTrajectory(Database& db,
                                             const std::string& job_id,
                                             const cell::CellModel& cell,
                                             std::size_t points,
                                             double speed_mm_per_s);

}  // namespace utcell::storage
