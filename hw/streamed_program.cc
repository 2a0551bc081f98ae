#include "hw/streamed_program.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "engine/core/errors.h"
#include "engine/core/format.h"

namespace utcell::hw {
namespace {

// What each controller's Load checks of the segment a → w, the segment
// i − 1 of the program: every axis within its speed at the segment's speed.
void CheckSegmentEndingAt(const PlannedMotion& kin, std::size_t i,
                          const StreamedWaypoint& a,
                          const StreamedWaypoint& w) {
  const double len = w.s_mm - a.s_mm;
  const PositionerAxis* axis = kin.positioner ? &*kin.positioner : nullptr;
  CheckSegmentAxisSpeeds("master", kin.master_model, axis, i - 1, a.q_master,
                         w.q_master, a.external_rad, w.external_rad, len,
                         a.segment_speed_mm_per_s);
  CheckSegmentAxisSpeeds("slave", kin.slave_model, nullptr, i - 1, a.q_slave,
                         w.q_slave, 0.0, 0.0, len, a.segment_speed_mm_per_s);
}

}  // namespace

void VectorPointSource::Read(std::size_t first, std::span<PlannedPoint> out) {
  if (first > points_.size() || out.size() > points_.size() - first)
    throw std::out_of_range("VectorPointSource::Read past the end");
  std::copy_n(points_.begin() + static_cast<std::ptrdiff_t>(first), out.size(),
              out.begin());
}

// --- WaypointStream ---------------------------------------------------------

WaypointStream::WaypointStream(const PlannedMotion& kinematics,
                               const MotionLimits& limits, PointSource& source)
    : kin_(kinematics), limits_(limits), source_(source), n_(source.size()) {
  if (n_ < 2) throw InvalidArgument("points", "a scan needs at least 2 points");
  CheckProgramInputs(kin_, limits_);
  timed_ = source.timed();
}

bool WaypointStream::ReadPoint() {
  if (read_ == n_) return false;
  if (read_ >= batch_first_ + batch_.size()) {
    batch_first_ = read_;
    batch_.resize(std::min(kPointReadBatch, n_ - read_));
    source_.Read(batch_first_, batch_);
  }
  const PlannedPoint& p = batch_[read_ - batch_first_];
  CheckPlannedPoint(kin_, read_, p);
  ahead_.push_back({p, MasterTcp(kin_, p)});
  ++read_;
  return true;
}

void WaypointStream::PushPending() {
  const std::size_t i = next_;
  // ahead_ holds i − 1 (when i > 0), i and i + 1 (when i + 1 < n).
  const std::size_t at = i > 0 ? 1 : 0;
  const Ahead& here = ahead_[at];
  const Ahead* prev = i > 0 ? &ahead_[0] : nullptr;
  const Ahead* next = i + 1 < n_ ? &ahead_[at + 1] : nullptr;
  const PlannedPoint& p = here.point;
  const double speed = kin_.speed_mm_per_s;

  StreamedWaypoint w;
  w.q_master = p.q_master;
  w.q_slave = p.q_slave;
  w.external_rad = kin_.positioner ? p.positioner_rad : 0.0;
  w.surface = {p.u_mm, p.v_mm, p.line};
  double length_in = 0.0;
  if (prev) {
    length_in = SegmentLengthMm(prev->tcp, here.tcp);
    w.s_mm = prev_.s_mm + length_in;
  }
  if (timed_) {
    PushTimed(w, prev, next);
    return;
  }
  double length_out = 0.0;
  if (next) {
    length_out = SegmentLengthMm(here.tcp, next->tcp);
    const double v_joint =
        SegmentJointSpeedLimit(kin_, p, next->point, length_out);
    if (v_joint < speed) ++speed_limited_;
    w.segment_speed_mm_per_s = std::min(speed, v_joint);
    w.line_output = SegmentLineOutput(p, next->point);
  }
  // The timing law's cap at the waypoint, then its forward pass.
  double cap = 0.0;
  if (prev && next) {
    cap = CornerPassSpeed(prev->tcp, here.tcp, next->tcp, length_in, length_out,
                          speed, limits_);
    cap = std::min(cap, prev_.segment_speed_mm_per_s);
    cap = std::min(cap, w.segment_speed_mm_per_s);
  }
  w.v = prev ? std::min(cap, timing::Reach(prev_.v, w.s_mm - prev_.s_mm,
                                           limits_.accel_mm_per_s2))
             : cap;
  // What each controller's Load checks of the segment that ends here.
  if (prev) CheckSegmentEndingAt(kin_, i, prev_, w);
  // A record per point on a line of at least two points.
  const auto same_line = [&](const Ahead* o) {
    return o && o->point.acquire && o->point.line == p.line;
  };
  if (p.acquire && p.line >= 0 && (same_line(prev) || same_line(next)))
    ++expected_records_;

  prev_ = w;
  pending_.push_back(w);
  if (prev) ahead_.pop_front();
  ++next_;
}

void WaypointStream::PushTimed(StreamedWaypoint& w, const Ahead* prev,
                               const Ahead* next) {
  const std::size_t i = next_;
  const PlannedPoint& p = ahead_[prev ? 1 : 0].point;
  w.timed = true;
  w.t_s = source_.TimeOf(i);
  if (next) {
    const double dt = source_.TimeOf(i + 1) - w.t_s;
    if (!(dt > 0) || !std::isfinite(dt))
      throw InvalidArgument("points[" + std::to_string(i + 1) + "]",
                            "a timed point's time must be after the one "
                            "before it");
    w.segment_speed_mm_per_s =
        SegmentLengthMm(ahead_[prev ? 1 : 0].tcp, next->tcp) / dt;
    w.plateau_mm_per_s = w.segment_speed_mm_per_s;
    w.v = w.segment_speed_mm_per_s;
    w.line_output = SegmentLineOutput(p, next->point);
  }
  if (prev) CheckSegmentEndingAt(kin_, i, prev_, w);
  // The points of the plan among the setpoints: a record each on a line.
  if (p.plan_point && p.acquire && p.line >= 0)
    expected_records_ += p.expected_records;
  prev_ = w;
  final_.push_back(w);
  if (prev) ahead_.pop_front();
  ++next_;
}

bool WaypointStream::Settle() {
  const double accel = limits_.accel_mm_per_s2;
  const std::size_t m = pending_.size();
  if (m == 0) return false;
  // Backward from the pessimistic b = 0 at the end of what is read, to the
  // last waypoint where the bound reaches the forward pass's speed.
  double b = 0.0;
  std::size_t k = m - 1;
  for (;;) {
    if (k + 1 < m)
      b = std::min(
          pending_[k].v,
          timing::Reach(b, pending_[k + 1].s_mm - pending_[k].s_mm, accel));
    if (b == pending_[k].v) break;
    if (k == 0) return false;
    --k;
  }
  // From there back the chain is the whole program's: TimingLaw's backward
  // pass, the same expressions on the same numbers.
  for (std::size_t j = k; j-- > 0;)
    pending_[j].v =
        std::min(pending_[j].v,
                 timing::Reach(pending_[j + 1].v,
                               pending_[j + 1].s_mm - pending_[j].s_mm, accel));
  for (std::size_t j = 0; j <= k; ++j) final_.push_back(pending_[j]);
  pending_.pop_front(k + 1);
  return true;
}

bool WaypointStream::Next(StreamedWaypoint* out) {
  const double accel = limits_.accel_mm_per_s2;
  if (timed_) {
    if (emitted_ == n_) return false;
    if (final_.empty()) {
      while (read_ < std::min(next_ + 2, n_)) ReadPoint();
      PushPending();
    }
    *out = final_.front();
    final_.pop_front();
    ++emitted_;
    return true;
  }
  for (;;) {
    const bool last = emitted_ + 1 == n_;
    if (final_.size() >= 2 || (last && final_.size() == 1)) {
      StreamedWaypoint& w = final_.front();
      w.t_s = t_;
      if (!last) {
        const StreamedWaypoint& b = final_[1];
        const double length = b.s_mm - w.s_mm;
        w.plateau_mm_per_s =
            timing::Plateau(w.v, b.v, w.segment_speed_mm_per_s, length, accel);
        t_ = timing::EndTime(
            t_, timing::PhasesOf(w.v, b.v, w.plateau_mm_per_s, length, accel));
      }
      *out = w;
      final_.pop_front();
      ++emitted_;
      return true;
    }
    if (emitted_ == n_) return false;
    // The next waypoint needs its neighbours read.
    while (read_ < std::min(next_ + 2, n_)) ReadPoint();
    PushPending();
    max_pending_ =
        std::max(max_pending_, pending_.size() + final_.size() + ahead_.size());
    if (pending_.size() >= settle_at_ || next_ == n_) {
      // A settle scans the pending waypoints: when it settles none, wait for
      // twice as many, so that a long deceleration costs linear time.
      settle_at_ = Settle() ? pending_.size() + 1 : 2 * pending_.size();
    }
  }
}

ProgramSurvey SurveyPrograms(const PlannedMotion& kinematics,
                             const MotionLimits& limits, PointSource& source) {
  WaypointStream stream(kinematics, limits, source);
  ProgramSurvey survey;
  StreamedWaypoint w;
  while (stream.Next(&w)) {
    ++survey.waypoints;
    survey.duration_s = w.t_s;
    survey.last_path_mm = w.s_mm;
  }
  survey.speed_limited_segments = stream.speed_limited_segments();
  survey.expected_records = stream.expected_records();
  return survey;
}

// --- ProgramWindow ----------------------------------------------------------

std::size_t ProgramWindowBytes() {
  return kPointReadBatch * sizeof(PlannedPoint) +
         4 * kWindowReadWaypoints * sizeof(StreamedWaypoint);
}

ProgramWindow::ProgramWindow(PlannedMotion kinematics, MotionLimits limits,
                             std::shared_ptr<PointSource> source,
                             ProgramSurvey survey)
    : kin_(std::move(kinematics)),
      limits_(limits),
      source_(std::move(source)),
      survey_(survey),
      stream_(kin_, limits_, *source_) {
  if (survey_.waypoints != stream_.size())
    throw InvalidArgument("survey", "the survey is of " +
                                        std::to_string(survey_.waypoints) +
                                        " waypoints, the source holds " +
                                        std::to_string(stream_.size()));
  ReadMore();
}

int ProgramWindow::AddReader() {
  readers_.push_back({first_, first_, first_});
  return static_cast<int>(readers_.size()) - 1;
}

bool ProgramWindow::ReadMore() {
  StreamedWaypoint w;
  std::size_t got = 0;
  while (got < kWindowReadWaypoints && stream_.Next(&w)) {
    window_.push_back(w);
    ++got;
  }
  max_held_ = std::max(max_held_, window_.size());
  return got > 0;
}

template <typename Enough>
void ProgramWindow::ReadUntil(Enough enough) {
  while (!enough() && ReadMore()) {
  }
}

const StreamedWaypoint& ProgramWindow::ReadAhead(std::size_t i) {
  if (i < first_)
    throw std::logic_error("ProgramWindow: waypoint " + std::to_string(i) +
                           " was released (the window starts at " +
                           std::to_string(first_) + ")");
  if (i >= waypoints())
    throw std::out_of_range("ProgramWindow: waypoint " + std::to_string(i) +
                            " of " + std::to_string(waypoints()));
  ReadUntil([&] { return i <= last(); });
  return window_[i - first_];
}

namespace {

// std::upper_bound of v over key(window[·]) as an absolute index, tried at
// hint and hint + 1 first. The window starts at `first`; the caller has made
// sure the answer lies in it (v ≥ the first key when first > 0).
template <typename Key>
std::size_t UpperBoundIn(const Ring<StreamedWaypoint>& w, std::size_t first,
                         double v, std::size_t hint, Key key) {
  const std::size_t end = first + w.size();
  const auto is_answer = [&](std::size_t j) {
    if (j < first || j > end) return false;
    const bool below = j == first ? first == 0 : key(w[j - 1 - first]) <= v;
    const bool above = j == end || v < key(w[j - first]);
    return below && above;
  };
  if (is_answer(hint)) return hint;
  if (is_answer(hint + 1)) return hint + 1;
  // The first element above v, by bisection.
  std::size_t lo = 0, count = w.size();
  while (count > 0) {
    const std::size_t step = count / 2;
    if (!(v < key(w[lo + step]))) {
      lo += step + 1;
      count -= step + 1;
    } else {
      count = step;
    }
  }
  return first + lo;
}

constexpr auto kTimeOf = [](const StreamedWaypoint& w) { return w.t_s; };
constexpr auto kPathOf = [](const StreamedWaypoint& w) { return w.s_mm; };

}  // namespace

std::size_t ProgramWindow::SegmentAtTime(Reader& r, double tau) {
  ReadUntil([&] { return complete() || window_.back().t_s > tau; });
  if (first_ > 0 && tau < window_.front().t_s)
    throw std::logic_error("ProgramWindow: time " + FormatNumber(tau) +
                           " s is before the window");
  const std::size_t j =
      UpperBoundIn(window_, first_, tau, r.time_hint, kTimeOf);
  r.time_hint = j;
  return std::clamp<std::size_t>(j == 0 ? 0 : j - 1, 0, waypoints() - 2);
}

std::size_t ProgramWindow::SegmentAtPath(Reader& r, double s) {
  const std::size_t j = UpperBoundPath(r, s);
  return std::clamp<std::size_t>(j == 0 ? 0 : j - 1, 0, waypoints() - 2);
}

std::size_t ProgramWindow::UpperBoundPath(int reader, double s) {
  return UpperBoundPath(readers_.at(static_cast<std::size_t>(reader)), s);
}

std::size_t ProgramWindow::UpperBoundPath(Reader& r, double s) {
  ReadUntil([&] { return complete() || window_.back().s_mm > s; });
  if (first_ > 0 && s < window_.front().s_mm)
    throw std::logic_error("ProgramWindow: path " + FormatNumber(s) +
                           " mm is before the window");
  const std::size_t j = UpperBoundIn(window_, first_, s, r.path_hint, kPathOf);
  r.path_hint = j;
  return j;
}

timing::Phases ProgramWindow::PhasesOf(std::size_t i) {
  const StreamedWaypoint& a = at(i);
  const StreamedWaypoint& b = at(i + 1);
  if (a.timed) {
    // A timed segment: constant speed from one point's time to the next's.
    timing::Phases g;
    g.va = g.vp = a.plateau_mm_per_s;
    g.tc = b.t_s - a.t_s;
    g.dc = b.s_mm - a.s_mm;
    return g;
  }
  return timing::PhasesOf(a.v, b.v, a.plateau_mm_per_s, b.s_mm - a.s_mm,
                          limits_.accel_mm_per_s2);
}

double ProgramWindow::PathAt(int reader, double tau) {
  if (tau <= 0.0) return 0.0;
  if (tau >= duration_s()) return last_path_mm();
  Reader& r = readers_.at(static_cast<std::size_t>(reader));
  const std::size_t i = SegmentAtTime(r, tau);
  const timing::Phases g = PhasesOf(i);
  const StreamedWaypoint& a = at(i);
  const StreamedWaypoint& b = at(i + 1);
  return a.s_mm + timing::PathInto(g, tau - a.t_s, b.s_mm - a.s_mm,
                                   limits_.accel_mm_per_s2);
}

double ProgramWindow::SpeedAt(int reader, double tau) {
  if (tau <= 0.0 || tau >= duration_s()) return 0.0;
  Reader& r = readers_.at(static_cast<std::size_t>(reader));
  const std::size_t i = SegmentAtTime(r, tau);
  return timing::SpeedInto(PhasesOf(i), tau - at(i).t_s,
                           limits_.accel_mm_per_s2);
}

ProgramPosition ProgramWindow::PositionAtPath(int reader, double s) {
  Reader& r = readers_.at(static_cast<std::size_t>(reader));
  ProgramPosition pos;
  pos.s_mm = std::clamp(s, 0.0, last_path_mm());
  const std::size_t i = SegmentAtPath(r, pos.s_mm);
  pos.segment = static_cast<int>(i);
  const double s0 = at(i).s_mm;
  const double len = at(i + 1).s_mm - s0;
  pos.fraction = std::clamp((pos.s_mm - s0) / len, 0.0, 1.0);
  return pos;
}

double ProgramWindow::TimeAtWaypoint(std::size_t i) {
  if (i >= waypoints())
    throw std::out_of_range("ProgramWindow: waypoint " + std::to_string(i) +
                            " of " + std::to_string(waypoints()));
  if (i >= first_ && i <= last()) return window_[i - first_].t_s;
  // Not in the window: a pass of its own, so as not to read the window that
  // far ahead.
  WaypointStream side(kin_, limits_, *source_);
  StreamedWaypoint w;
  for (std::size_t k = 0; k <= i; ++k) side.Next(&w);
  return w.t_s;
}

Joints ProgramWindow::JointsAt(ProgramArm arm, const ProgramPosition& pos) {
  const auto i = static_cast<std::size_t>(pos.segment);
  const StreamedWaypoint& a = at(i);
  const StreamedWaypoint& b = at(i + 1);
  if (arm == ProgramArm::kMaster)
    return a.q_master + pos.fraction * (b.q_master - a.q_master);
  return a.q_slave + pos.fraction * (b.q_slave - a.q_slave);
}

double ProgramWindow::ExternalAt(const ProgramPosition& pos) {
  const auto i = static_cast<std::size_t>(pos.segment);
  const double a = at(i).external_rad;
  return a + pos.fraction * (at(i + 1).external_rad - a);
}

void ProgramWindow::SurfaceAt(const ProgramPosition& pos, int* line,
                              double* u_mm, double* v_mm) {
  const int last_index = static_cast<int>(waypoints()) - 1;
  const auto i =
      static_cast<std::size_t>(std::clamp(pos.segment, 0, last_index));
  const std::size_t j = std::min<std::size_t>(i + 1, last_index);
  const StreamedWaypoint& a = at(i);
  const SurfaceWaypoint p =
      SurfaceBetween(a.surface, at(j).surface, pos.fraction);
  *line = p.line;
  *u_mm = p.u_mm;
  *v_mm = p.v_mm;
}

void ProgramWindow::Release(int reader, double tau) {
  Reader& r = readers_.at(static_cast<std::size_t>(reader));
  if (tau <= window_.front().t_s) return;
  r.mark = std::max(r.mark, SegmentAtTime(r, tau));
  Trim();
}

void ProgramWindow::RemoveReader(int reader) {
  readers_.at(static_cast<std::size_t>(reader)).mark =
      std::numeric_limits<std::size_t>::max();
  Trim();
}

void ProgramWindow::Trim() {
  std::size_t low = std::numeric_limits<std::size_t>::max();
  for (const Reader& o : readers_) low = std::min(low, o.mark);
  // The last waypoint stays: every lookup needs one.
  if (first_ >= low || window_.size() <= 1) return;
  const std::size_t drop = std::min(low - first_, window_.size() - 1);
  window_.pop_front(drop);
  first_ += drop;
}

}  // namespace utcell::hw
