#pragma once

// The two controllers' programs built and timed a window at a time, from plan
// points read in order (a PointSource: the job's stored trajectory.bin), so
// that a scan holds a few thousand waypoints however many points it has.
//
// BuildPrograms and TimingLaw (hw/motion.h) do the same over whole arrays;
// the waypoints here are theirs bit for bit:
// - the path parameter, the segment and pass speeds apply BuildPrograms'
//   rules (the same functions) to a point and its neighbours;
// - the forward pass of the timing law is causal, and the time a running sum
//   in order;
// - the backward pass (the deceleration ahead) is run from the end of what
//   has been read with the pessimistic start v = 0. Each speed it gives is a
//   lower bound of the whole program's (x², +, √ and min are monotone in IEEE
//   arithmetic). Where one equals the forward pass's cap, so does the whole
//   program's, and from there back the two chains are the same operations on
//   the same numbers: the waypoints up to there are final. Otherwise more
//   points are read. The lookahead is about v² / 2a of path (1.25 mm at
//   50 mm/s and 1000 mm/s²).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "hw/motion.h"

namespace utcell::hw {

/// Points a WaypointStream reads from its source at a time, and waypoints a
/// ProgramWindow reads ahead at a time.
inline constexpr std::size_t kPointReadBatch = 4096;
inline constexpr std::size_t kWindowReadWaypoints = 256;

/// The plan's points, read in order (a pass may start again from 0).
class PointSource {
 public:
  virtual ~PointSource() = default;
  virtual std::size_t size() const = 0;
  /// Points [first, first + out.size()) into `out`. Throws what the backing
  /// store throws.
  virtual void Read(std::size_t first, std::span<PlannedPoint> out) = 0;
  /// Whether the points carry their own times (the setpoints of a program
  /// executed at the controllers' cycle, hw/program_execution.h): the
  /// streams then take point i as reached at TimeOf(i) (strictly
  /// increasing, TimeOf(0) = 0) instead of the timing law, the joints (and
  /// the path parameter) linear in time between points.
  virtual bool timed() const { return false; }
  virtual double TimeOf(std::size_t) const { return 0.0; }
};

/// Points held in memory.
class VectorPointSource final : public PointSource {
 public:
  explicit VectorPointSource(std::vector<PlannedPoint> points)
      : points_(std::move(points)) {}
  std::size_t size() const override { return points_.size(); }
  void Read(std::size_t first, std::span<PlannedPoint> out) override;

 private:
  std::vector<PlannedPoint> points_;
};

/// A FIFO in one array used as a ring (its capacity doubles when full):
/// O(1) indexing without std::deque's per-node allocations (a deque node
/// holds two or three of these structs).
template <typename T>
class Ring {
 public:
  std::size_t size() const { return size_; }
  bool empty() const { return size_ == 0; }
  T& operator[](std::size_t i) { return buf_[(head_ + i) & mask_]; }
  const T& operator[](std::size_t i) const { return buf_[(head_ + i) & mask_]; }
  T& front() { return (*this)[0]; }
  const T& front() const { return (*this)[0]; }
  T& back() { return (*this)[size_ - 1]; }
  const T& back() const { return (*this)[size_ - 1]; }
  void push_back(const T& x) {
    if (size_ == buf_.size()) {
      std::vector<T> grown(buf_.empty() ? 16 : 2 * buf_.size());
      for (std::size_t i = 0; i < size_; ++i) grown[i] = (*this)[i];
      buf_ = std::move(grown);
      mask_ = buf_.size() - 1;
      head_ = 0;
    }
    buf_[(head_ + size_) & mask_] = x;
    ++size_;
  }
  /// Drops the first n (≤ size()).
  void pop_front(std::size_t n = 1) {
    head_ = (head_ + n) & mask_;
    size_ -= n;
  }

 private:
  std::vector<T> buf_;
  std::size_t mask_ = 0;  // capacity − 1 (a power of two)
  std::size_t head_ = 0;
  std::size_t size_ = 0;
};

/// One waypoint of both programs, its timing and its planned surface point.
struct StreamedWaypoint {
  Joints q_master = Joints::Zero();
  Joints q_slave = Joints::Zero();
  double external_rad = 0.0;  ///< the positioner (the master's external axis)
  double s_mm = 0.0;          ///< path parameter
  double t_s = 0.0;           ///< time the waypoint is reached
  double v = 0.0;             ///< speed it is passed at (the law's)
  /// Of the segment to the next waypoint (0 on the last waypoint): the
  /// commanded speed, the law's plateau, the digital output word.
  double segment_speed_mm_per_s = 0.0;
  double plateau_mm_per_s = 0.0;
  int line_output = -1;
  /// Its time is the point's own (PointSource::timed): the segment to the
  /// next waypoint is run at the constant speed plateau_mm_per_s.
  bool timed = false;
  SurfaceWaypoint surface;  ///< the plan point's (u, v, line)
};

/// The waypoints of a plan in order, each once its timing is final.
class WaypointStream {
 public:
  /// `kinematics`: the models, bases, tools, positioner and speed (its
  /// points are not read). Throws as CheckProgramInputs, and
  /// InvalidArgument("points") for a source of fewer than 2 points. Next
  /// throws what BuildPrograms throws for a point (CheckPlannedPoint) and
  /// what a controller's Load throws for a segment (CheckSegmentAxisSpeeds),
  /// when it reaches it.
  WaypointStream(const PlannedMotion& kinematics, const MotionLimits& limits,
                 PointSource& source);

  /// The next waypoint; false after the last.
  bool Next(StreamedWaypoint* out);

  std::size_t size() const { return n_; }
  /// Of the waypoints read so far (all of them once Next gave false):
  /// segments slowed below the commanded speed (ProgramPair's count), and
  /// the records a fault-free run gives (EmulatedCell::expected_records).
  int speed_limited_segments() const { return speed_limited_; }
  std::uint64_t expected_records() const { return expected_records_; }
  /// The most waypoints it held at once (read ahead, not yet final).
  std::size_t max_pending() const { return max_pending_; }

 private:
  struct Ahead {
    PlannedPoint point;
    Eigen::Vector3d tcp;
  };
  // Reads point `read_` into ahead_; false when there is none.
  bool ReadPoint();
  // Turns the oldest point of ahead_ whose neighbours are read into a
  // pending waypoint with its forward-pass speed.
  void PushPending();
  // PushPending of a timed source's point: its time, the segment's
  // constant speed, the checks; final at once.
  void PushTimed(StreamedWaypoint& w, const Ahead* prev, const Ahead* next);
  // Makes final the pending waypoints up to the last one whose speed the
  // backward pass fixes; false when none is.
  bool Settle();

  const PlannedMotion& kin_;
  MotionLimits limits_;
  PointSource& source_;
  std::size_t n_ = 0;
  std::vector<PlannedPoint> batch_;
  std::size_t batch_first_ = 0;
  std::size_t read_ = 0;  // points read from the source
  std::size_t next_ = 0;  // index of the next waypoint to push as pending
  Ring<Ahead> ahead_;     // points next_ − 1 (when > 0) … read_ − 1
  // Waypoint next_ − 1 as pushed (its speed the forward pass's).
  StreamedWaypoint prev_;
  // Waypoints whose speed is the forward pass's (an upper bound), in order.
  Ring<StreamedWaypoint> pending_;
  std::size_t settle_at_ = 1;  // pending size at which Settle runs next
  // Waypoints whose speed is final; the first one's time is t_.
  Ring<StreamedWaypoint> final_;
  double t_ = 0.0;
  std::size_t emitted_ = 0;
  int speed_limited_ = 0;
  std::uint64_t expected_records_ = 0;
  std::size_t max_pending_ = 0;
  bool timed_ = false;  // the source's points carry their times
};

/// What one pass over all the points finds, holding none of them.
struct ProgramSurvey {
  std::size_t waypoints = 0;
  double duration_s = 0.0;    ///< the law's (TimingLaw::duration_s)
  double last_path_mm = 0.0;  ///< the path parameter at the last waypoint
  int speed_limited_segments = 0;
  std::uint64_t expected_records = 0;
};

/// A WaypointStream run to its end: checks every point and segment. Throws
/// as WaypointStream.
ProgramSurvey SurveyPrograms(const PlannedMotion& kinematics,
                             const MotionLimits& limits, PointSource& source);

/// What a ProgramWindow holds, estimated: its stream's batch of points, and
/// four read-aheads of waypoints (the lag between the two controllers and
/// the backward pass's lookahead are a few waypoints on the seeds' scans;
/// ProgramWindow::max_held measures it). Never throws.
std::size_t ProgramWindowBytes();

/// Which arm's program a reader of a ProgramWindow runs.
enum class ProgramArm { kMaster, kSlave };

/// The waypoints the controllers are executing: read ahead from a
/// WaypointStream as lookups need them, dropped once every reader has moved
/// past them (Release). The lookups are TimingLaw's and a MotionProgram's,
/// with the same results bit for bit. Not thread-safe: one thread (the
/// acquisition loop) makes every call. Lookups behind what was released
/// throw std::logic_error.
class ProgramWindow {
 public:
  /// `survey` is SurveyPrograms of the same arguments. Throws as
  /// WaypointStream.
  ProgramWindow(PlannedMotion kinematics, MotionLimits limits,
                std::shared_ptr<PointSource> source, ProgramSurvey survey);
  ProgramWindow(const ProgramWindow&) = delete;
  ProgramWindow& operator=(const ProgramWindow&) = delete;

  const PlannedMotion& kinematics() const { return kin_; }
  std::size_t waypoints() const { return survey_.waypoints; }
  double duration_s() const { return survey_.duration_s; }
  double last_path_mm() const { return survey_.last_path_mm; }

  /// A reader: an id for the hints and the release mark of one controller.
  int AddReader();
  /// The reader will look up nothing before program time tau_s again.
  void Release(int reader, double tau_s);
  /// The reader will look up nothing again (a controller loading another
  /// program): it no longer holds waypoints in the window.
  void RemoveReader(int reader);

  /// TimingLaw::PathAt, SpeedAt, PositionAtPath, TimeAtWaypoint.
  double PathAt(int reader, double tau_s);
  double SpeedAt(int reader, double tau_s);
  ProgramPosition PositionAtPath(int reader, double s_mm);
  /// Waypoint i's time: O(1) in the window, a pass over the source up to i
  /// beyond it (a controller's stop point, looked up once at Load).
  double TimeAtWaypoint(std::size_t i);
  /// std::upper_bound of the path parameters (UpperBoundFrom).
  std::size_t UpperBoundPath(int reader, double s_mm);

  /// Waypoint i (in the window or ahead of it).
  const StreamedWaypoint& at(std::size_t i) {
    if (i >= first_ && i - first_ < window_.size()) return window_[i - first_];
    return ReadAhead(i);
  }
  /// JointsAtPath / ExternalAtPath at a position PositionAtPath gave.
  Joints JointsAt(ProgramArm arm, const ProgramPosition& pos);
  double ExternalAt(const ProgramPosition& pos);
  /// PlannedSurfacePosition at a position of the master.
  void SurfaceAt(const ProgramPosition& pos, int* line, double* u_mm,
                 double* v_mm);

  /// Waypoints held now, and the most held at once.
  std::size_t held() const { return window_.size(); }
  std::size_t max_held() const { return max_held_; }

 private:
  struct Reader {
    std::size_t time_hint = 0;
    std::size_t path_hint = 0;
    std::size_t mark = 0;  // first waypoint it may still look up
  };
  // Reads waypoints until `enough` holds or the stream ends.
  template <typename Enough>
  void ReadUntil(Enough enough);
  bool ReadMore();
  // at() beyond the window: reads up to waypoint i, or throws.
  const StreamedWaypoint& ReadAhead(std::size_t i);
  // Drops the waypoints before every reader's mark (the last one stays).
  void Trim();
  std::size_t last() const { return first_ + window_.size() - 1; }
  bool complete() const { return first_ + window_.size() == waypoints(); }
  std::size_t SegmentAtTime(Reader& r, double tau_s);
  std::size_t SegmentAtPath(Reader& r, double s_mm);
  std::size_t UpperBoundPath(Reader& r, double s_mm);
  timing::Phases PhasesOf(std::size_t i);

  PlannedMotion kin_;
  MotionLimits limits_;
  std::shared_ptr<PointSource> source_;
  ProgramSurvey survey_;
  WaypointStream stream_;
  Ring<StreamedWaypoint> window_;
  std::size_t first_ = 0;  // index of window_.front()
  std::vector<Reader> readers_;
  std::size_t max_held_ = 0;
};

}  // namespace utcell::hw
