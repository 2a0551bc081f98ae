#include "storage/trajectory_reader.h"

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>

#include "hw/cell_plan.h"
#include "storage/artifact_repository.h"
#include "storage/trajectory_file.h"

namespace utcell::storage {
namespace {

// The sections of a job's trajectory.bin the cell reads: the point frames,
// the positioner angles and both arms' joints.
struct TrajectorySections {
  std::uint64_t size = 0;  // of the whole blob
  std::uint64_t frames = 0, angles = 0, master = 0, slave = 0;
};

ArtifactReader OpenTrajectory(Database& db, const std::string& job_id) {
  std::optional<ArtifactReader> reader =
      ArtifactReader::Open(db, job_id, "trajectory.bin");
  if (!reader)
    throw TrajectoryError(
        "the job's trajectory.bin, which the planning stage "
        "stores, is missing");
  return std::move(*reader);
}

TrajectorySections LocateSections(const ArtifactReader& reader,
                                  std::size_t points) {
  TrajectoryLayout layout;
  const auto read = [&](std::uint64_t offset, std::span<std::byte> out) {
    reader.Read(offset, out);
  };
  try {
    layout = ReadTrajectoryLayout(reader.size(), read);
  } catch (const std::runtime_error& e) {
    throw TrajectoryError(
        std::string("the job's trajectory.bin does not decode: ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw TrajectoryError(
        std::string("the job's trajectory.bin does not decode: ") + e.what());
  }
  if (layout.points != points || points == 0 || !layout.positioner_offset ||
      layout.robots.size() != 2 || layout.robots[0].role != "master" ||
      layout.robots[1].role != "slave")
    throw TrajectoryError("the job's trajectory.bin holds " +
                          std::to_string(layout.points) + " points and " +
                          std::to_string(layout.robots.size()) +
                          " robots, not the plan's " + std::to_string(points) +
                          " points with the positioner, master and slave");
  return {reader.size(), layout.points_offset, *layout.positioner_offset,
          layout.robots[0].joints_offset, layout.robots[1].joints_offset};
}

// Points [first, first + out.size()) of the stored plan as the cell's
// planned points (hw::PlannedPointOf), through buffers kept between calls.
class PointDecoder {
 public:
  void Read(const ArtifactReader& reader, const TrajectorySections& at,
            const cell::CellModel& cell, std::size_t first,
            std::span<hw::PlannedPoint> out) {
    using Layout = TrajectoryLayout;
    const std::size_t k = out.size();
    frames_.resize(k * Layout::kPointBytes);
    theta_.resize(k);
    q_master_.resize(k * 6);
    q_slave_.resize(k * 6);
    reader.Read(at.frames + first * Layout::kPointBytes, frames_);
    reader.Read(at.angles + first * sizeof(double),
                std::as_writable_bytes(std::span(theta_)));
    reader.Read(at.master + first * Layout::kJointBytes,
                std::as_writable_bytes(std::span(q_master_)));
    reader.Read(at.slave + first * Layout::kJointBytes,
                std::as_writable_bytes(std::span(q_slave_)));
    for (std::size_t i = 0; i < k; ++i) {
      const std::byte* f = frames_.data() + i * Layout::kPointBytes;
      std::int32_t line = 0;
      double u = 0.0, v = 0.0;
      std::memcpy(&line, f, sizeof line);
      std::memcpy(&u, f + 4, sizeof u);
      std::memcpy(&v, f + 12, sizeof v);
      out[i] = hw::PlannedPointOf(cell, hw::Joints(q_master_.data() + 6 * i),
                                  hw::Joints(q_slave_.data() + 6 * i), line, u,
                                  v, theta_[i]);
    }
  }

 private:
  std::vector<std::byte> frames_;
  std::vector<double> theta_, q_master_, q_slave_;
};

double FirstPositionerRad(const ArtifactReader& reader,
                          const TrajectorySections& at) {
  double theta0 = 0.0;
  reader.Read(at.angles, std::as_writable_bytes(std::span(&theta0, 1)));
  return theta0;
}

// The plan's points read back from the job's trajectory.bin a batch at a
// time, through a read-only connection of its own: the acquisition loop
// reads while the sink's thread writes through the job's connection, and a
// connection is used by one thread at a time. Each batch opens the blob
// afresh, so no read transaction stays open between batches (one would keep
// the WAL from being checkpointed for the whole scan).
class StoredTrajectorySource final : public hw::PointSource {
 public:
  StoredTrajectorySource(const std::string& db_path, std::string job_id,
                         cell::CellModel cell, std::size_t points,
                         std::vector<bool> triggers)
      : db_(db_path, ReadOnly()),
        job_id_(std::move(job_id)),
        cell_(std::move(cell)),
        triggers_(std::move(triggers)) {
    const ArtifactReader reader = OpenTrajectory(db_, job_id_);
    sections_ = LocateSections(reader, points);
    theta0_ = FirstPositionerRad(reader, sections_);
    if (triggers_.size() != points)
      throw TrajectoryError("the plan's triggers are not one a point");
  }

  std::size_t size() const override { return triggers_.size(); }
  double first_positioner_rad() const { return theta0_; }

  void Read(std::size_t first, std::span<hw::PlannedPoint> out) override {
    if (first > size() || out.size() > size() - first)
      throw std::out_of_range("StoredTrajectorySource::Read past the end");
    try {
      const ArtifactReader reader = OpenTrajectory(db_, job_id_);
      if (reader.size() != sections_.size)
        throw TrajectoryError(
            "the job's trajectory.bin changed during the scan");
      decoder_.Read(reader, sections_, cell_, first, out);
    } catch (const Error& e) {
      throw TrajectoryError(std::string("reading the job's trajectory.bin: ") +
                            e.what());
    }
    for (std::size_t i = 0; i < out.size(); ++i)
      out[i].acquire = out[i].acquire && triggers_[first + i];
  }

 private:
  static OpenOptions ReadOnly() {
    OpenOptions o;
    o.mode = OpenOptions::Mode::kReadOnly;
    return o;
  }
  Database db_;
  std::string job_id_;
  cell::CellModel cell_;
  std::vector<bool> triggers_;
  TrajectorySections sections_;
  double theta0_ = 0.0;
  PointDecoder decoder_;
};

}  // namespace

StoredTrajectoryPoints ReadStoredTrajectory(const std::string& db_path,
                                            const std::string& job_id,
                                            const cell::CellModel& cell,
                                            std::size_t points,
                                            std::vector<bool> triggers) {
  auto source = std::make_shared<StoredTrajectorySource>(
      db_path, job_id, cell, points, std::move(triggers));
  const double theta0 = source->first_positioner_rad();
  return {std::move(source), theta0};
}

hw::PlannedMotion MotionFromStoredTrajectory(Database& db,
                                             const std::string& job_id,
                                             const cell::CellModel& cell,
                                             std::size_t points,
                                             double speed_mm_per_s) {
  const ArtifactReader reader = OpenTrajectory(db, job_id);
  const TrajectorySections sections = LocateSections(reader, points);
  hw::PlannedMotion m = hw::CellMotion(
      cell, FirstPositionerRad(reader, sections), speed_mm_per_s);
  m.points.resize(points);
  // A window of points at a time from each of the four sections.
  constexpr std::size_t kWindow = 4096;
  PointDecoder decoder;
  for (std::size_t first = 0; first < points; first += kWindow) {
    const std::size_t k = std::min(kWindow, points - first);
    decoder.Read(reader, sections, cell, first,
                 std::span(m.points).subspan(first, k));
  }
  return m;
}

}  // namespace utcell::storage
