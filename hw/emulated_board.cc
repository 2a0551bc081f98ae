#include "hw/emulated_board.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/core/errors.h"
#include "engine/core/require.h"
#include "hw/noise.h"

namespace utcell::hw {
TriggerRateCheck CheckTriggerRate(double speed_mm_per_s, double increment_mm,
                                  double sample_rate_hz, double prf_hz) {
  RequirePositive(speed_mm_per_s, "speed_mm_per_s",
                  " must be a finite number > 0");
  RequirePositive(increment_mm, "increment_mm", " must be a finite number > 0");
  RequirePositive(sample_rate_hz, "sample_rate_hz",
                  " must be a finite number > 0");
  RequirePositive(prf_hz, "prf_hz", " must be a finite number > 0");
  TriggerRateCheck c;
  c.required_hz = speed_mm_per_s / increment_mm;
  c.board_limit_hz = sample_rate_hz;
  c.prf_limit_hz = prf_hz;
  c.exceeds_board = c.required_hz > sample_rate_hz;
  c.exceeds_prf = c.required_hz > prf_hz;
  return c;
}

EmulatedPositionBoard::EmulatedPositionBoard(
    const EmulatedStaubliController* master, const RobotController* slave,
    BoardKinematics kin, BoardEmulation emulation)
    : master_(master), slave_(slave), kin_(std::move(kin)), emu_(emulation) {
  kinematics::ValidateModel(kin_.model);
  if (kin_.positioner) ValidatePositionerAxis(*kin_.positioner);
  if (!(emu_.missed_trigger_rate >= 0.0 && emu_.missed_trigger_rate <= 1.0)) {
    std::ostringstream msg;
    msg << "missed_trigger_rate = " << emu_.missed_trigger_rate
        << " must lie in [0, 1]";
    throw InvalidArgument("missed_trigger_rate", msg.str());
  }
}

void EmulatedPositionBoard::Configure(const BoardSettings& s) {
  if (!(s.increment_mm >= kBoardMinIncrementMm) ||
      !std::isfinite(s.increment_mm)) {
    std::ostringstream msg;
    msg << "increment_mm = " << s.increment_mm
        << " is below the board's smallest increment of "
        << kBoardMinIncrementMm << " mm";
    throw InvalidArgument("increment_mm", msg.str());
  }
  if (!(s.sample_rate_hz > 0.0 && s.sample_rate_hz <= kBoardMaxSampleRateHz)) {
    std::ostringstream msg;
    msg << "sample_rate_hz = " << s.sample_rate_hz << " must lie in (0, "
        << kBoardMaxSampleRateHz << "] Hz";
    throw InvalidArgument("sample_rate_hz", msg.str());
  }
  settings_ = s;
}

const Eigen::Vector3d& EmulatedPositionBoard::WaypointTcp(int i) {
  for (CachedTcp& c : tcp_cache_)
    if (c.waypoint == i) return c.p;
  // Replace the entry of the lower waypoint: the scan moves forward.
  CachedTcp& c =
      tcp_cache_[tcp_cache_[0].waypoint < tcp_cache_[1].waypoint ? 0 : 1];
  const Eigen::Isometry3d X_WF =
      kin_.X_WB *
      kinematics::ForwardKinematics(
          kin_.model, master_->WaypointJoints(static_cast<std::size_t>(i)));
  c.waypoint = i;
  c.p = (X_WF * kin_.X_FT).translation();
  return c.p;
}

Eigen::Vector3d EmulatedPositionBoard::Tcp(double t_s) {
  const ProgramPosition pos = master_->PositionAtPath(master_->PathAtTime(t_s));
  // The arm's TCP at positioner angle 0, interpolated between the waypoints;
  // the positioner's turn is applied exactly, so the arc it adds is not
  // replaced by a chord however long the segment.
  const Eigen::Vector3d a = WaypointTcp(pos.segment);
  const Eigen::Vector3d& b = WaypointTcp(pos.segment + 1);
  const Eigen::Vector3d p = a + pos.fraction * (b - a);
  if (!kin_.positioner) return p;
  const auto i = static_cast<std::size_t>(pos.segment);
  const double ext_a = master_->WaypointExternal(i);
  const double theta =
      ext_a + pos.fraction * (master_->WaypointExternal(i + 1) - ext_a);
  return PositionerMotion(kin_.positioner, theta) * p;
}

void EmulatedPositionBoard::Arm(double t_s) {
  armed_ = true;
  t_arm_ = t_s;
  cycle_s_ = master_->cycle_s();
  for (CachedTcp& c : tcp_cache_) c.waypoint = -1;
  next_waypoint_hint_ = 0;
  knot_t_a_ = t_s;
  knot_t_b_ = NextKnot(t_s);
  p_knot_a_ = Tcp(t_s);
  p_knot_b_ = Tcp(knot_t_b_);
  p_knot0_ = 0.0;
  knot_len_ = (p_knot_b_ - p_knot_a_).norm();
  n_next_ = 0;
  gate_ = -1;
  next_threshold_ = 0.0;
  sequence_ = 0;
  merged_ = 0;
}

double EmulatedPositionBoard::SampleTime(std::int64_t n) const {
  return t_arm_ + static_cast<double>(n) / settings_.sample_rate_hz;
}

double EmulatedPositionBoard::PathAtSample(std::int64_t n) const {
  const double f = std::clamp(
      (SampleTime(n) - knot_t_a_) / (knot_t_b_ - knot_t_a_), 0.0, 1.0);
  return p_knot0_ + f * knot_len_;
}

double EmulatedPositionBoard::NextKnot(double t_a) {
  // The cycle containing t_a, and the first waypoint passed after t_a in it.
  const double x = (t_a - t_arm_) / cycle_s_;
  auto k = static_cast<std::int64_t>(std::floor(x + 1e-9));
  double t_k1 = t_arm_ + static_cast<double>(k + 1) * cycle_s_;
  if (t_k1 <= t_a + 1e-12) {
    ++k;
    t_k1 += cycle_s_;
  }
  const double t_k = t_k1 - cycle_s_;
  const double s_k = master_->SetpointPath(k);
  const double s_k1 = master_->SetpointPath(k + 1);
  if (s_k1 <= s_k) return t_k1;
  const double s_a = master_->PathAtTime(t_a);
  const std::size_t i =
      master_->UpperBoundPath(s_a + 1e-12, next_waypoint_hint_);
  next_waypoint_hint_ = i;
  if (i == master_->waypoints()) return t_k1;
  const double s_i = master_->WaypointPath(i);
  if (s_i >= s_k1) return t_k1;
  const double t_i = t_k + cycle_s_ * (s_i - s_k) / (s_k1 - s_k);
  return t_i > t_a + 1e-12 ? std::min(t_i, t_k1) : t_k1;
}

void EmulatedPositionBoard::AdvanceKnot() {
  p_knot0_ += knot_len_;
  knot_t_a_ = knot_t_b_;
  knot_t_b_ = NextKnot(knot_t_a_);
  p_knot_a_ = p_knot_b_;
  p_knot_b_ = Tcp(knot_t_b_);
  knot_len_ = (p_knot_b_ - p_knot_a_).norm();
}

void EmulatedPositionBoard::Emit(std::int64_t n, int line, int merged,
                                 std::vector<TriggerEvent>* out) {
  TriggerEvent e;
  e.sequence = sequence_++;
  e.time_s = SampleTime(n);
  e.q_master = master_->EncoderJoints(e.time_s);
  e.q_slave = slave_->EncoderJoints(e.time_s);
  if (master_->external_axis())
    e.positioner_rad = master_->EncoderExternal(e.time_s);
  e.master_position = master_->Status(e.time_s).position;
  e.line = line;
  e.merged_increments = merged;
  merged_ += static_cast<std::uint64_t>(merged);
  if (emu_.missed_trigger_rate > 0.0) {
    e.pulse_delivered =
        Uniform01(NoiseKey(emu_.seed, kStreamMissedTrigger, e.sequence)) >=
        emu_.missed_trigger_rate;
  }
  out->push_back(e);
}

void EmulatedPositionBoard::ProcessSample(std::int64_t n,
                                          std::vector<TriggerEvent>* out,
                                          int* count) {
  const double inc = settings_.increment_mm;
  const double p = PathAtSample(n);
  const int g = master_->LineOutput(SampleTime(n));
  const std::size_t before = out->size();
  if (gate_ >= 0) {
    if (p >= next_threshold_) {
      const double crossed = std::floor((p - next_threshold_) / inc) + 1.0;
      Emit(n, gate_, static_cast<int>(crossed) - 1, out);
      next_threshold_ += crossed * inc;
    } else if (g != gate_ && p >= next_threshold_ - 0.5 * inc) {
      Emit(n, gate_, 0, out);
      next_threshold_ += inc;
    }
  }
  if (g != gate_) {
    if (g >= 0) {
      Emit(n, g, 0, out);
      next_threshold_ = p + inc;
    }
    gate_ = g;
  }
  *count += static_cast<int>(out->size() - before);
}

int EmulatedPositionBoard::Poll(double until_s,
                                std::vector<TriggerEvent>* out) {
  if (!armed_) return 0;
  const double f = settings_.sample_rate_hz;
  const auto n_until =
      static_cast<std::int64_t>(std::floor((until_s - t_arm_) * f + 1e-9));
  int count = 0;
  while (n_next_ <= n_until) {
    const double t_b = knot_t_b_;
    if (SampleTime(n_next_) > t_b + 1e-12) {
      AdvanceKnot();
      continue;
    }
    const std::int64_t n_knot_end = std::min(
        n_until,
        static_cast<std::int64_t>(std::floor((t_b - t_arm_) * f + 1e-9)));
    if (n_knot_end < n_next_) {
      AdvanceKnot();
      continue;
    }
    // Next sample at which something can happen in this interval.
    std::int64_t n_event = n_knot_end + 1;
    if (gate_ >= 0 && knot_len_ > 0.0) {
      std::int64_t n = n_next_;
      if (PathAtSample(n_knot_end) >= next_threshold_) {
        // First sample at or past the threshold (monotone in n).
        std::int64_t lo = n_next_, hi = n_knot_end;
        while (lo < hi) {
          const std::int64_t mid = lo + (hi - lo) / 2;
          if (PathAtSample(mid) >= next_threshold_) {
            hi = mid;
          } else {
            lo = mid + 1;
          }
        }
        n = lo;
        n_event = std::min(n_event, n);
      }
    }
    if (master_->LineOutput(SampleTime(n_knot_end)) != gate_) {
      std::int64_t lo = n_next_, hi = n_knot_end;
      while (lo < hi) {
        const std::int64_t mid = lo + (hi - lo) / 2;
        if (master_->LineOutput(SampleTime(mid)) != gate_) {
          hi = mid;
        } else {
          lo = mid + 1;
        }
      }
      n_event = std::min(n_event, lo);
    }
    if (n_event > n_knot_end) {
      n_next_ = n_knot_end + 1;
      continue;
    }
    ProcessSample(n_event, out, &count);
    n_next_ = n_event + 1;
  }
  return count;
}

}  // namespace utcell::hw
