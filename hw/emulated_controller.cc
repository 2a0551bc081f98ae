#include "hw/emulated_controller.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <sstream>

#include "engine/core/errors.h"
#include "hw/noise.h"

namespace utcell::hw {

namespace {

std::atomic<std::uint64_t> g_last_state_id{0};

// The last few setpoints one thread computed, keyed by (state id, cycle). An
// acquisition asks for the same two cycles many times in a row: the encoders
// of both joints and the external axis, the status and the line output at one
// trigger time all interpolate between setpoints k and k + 1, each of which
// costs a program-time and a timing-law lookup. Zero-initialised entries never
// match (state ids start at 1).
struct SetpointMemo {
  static constexpr int kEntries = 8;
  struct Entry {
    std::uint64_t state = 0;
    std::int64_t k = 0;
    double s = 0.0;
  };
  Entry entries[kEntries];
  unsigned next = 0;
};

thread_local SetpointMemo t_setpoints;

}  // namespace

void RobotController::Load(std::shared_ptr<ProgramWindow> /*window*/,
                           ProgramArm /*arm*/) {
  throw InvalidArgument("program", std::string(name()) +
                                       ": this controller takes whole "
                                       "programs only, not streamed ones");
}

std::string_view ToString(ControllerState state) {
  switch (state) {
    case ControllerState::kIdle:
      return "idle";
    case ControllerState::kLoaded:
      return "loaded";
    case ControllerState::kRunning:
      return "running";
    case ControllerState::kPaused:
      return "paused";
    case ControllerState::kFinished:
      return "finished";
    case ControllerState::kStopped:
      return "stopped";
    case ControllerState::kFaulted:
      return "faulted";
  }
  return "?";
}

namespace {
constexpr double kMaxJitterSigmas = 6.0;
}  // namespace

EmulatedStaubliController::EmulatedStaubliController(
    std::string name, kinematics::OpwModel model, ControllerEmulation emulation,
    std::optional<PositionerAxis> external_axis)
    : name_(std::move(name)),
      model_(std::move(model)),
      emu_(emulation),
      axis_(std::move(external_axis)) {
  kinematics::ValidateModel(model_);
  if (axis_) ValidatePositionerAxis(*axis_);
  if (!(emu_.cycle_s > 0.0 && emu_.cycle_s <= 1.0))
    throw InvalidArgument("cycle_s", "cycle_s must lie in (0, 1] s");
  if (!(emu_.start_latency_s >= 0.0) || !std::isfinite(emu_.start_latency_s))
    throw InvalidArgument("start_latency_s", "start_latency_s must be >= 0");
  if (!(emu_.cycle_jitter_s >= 0.0) || !std::isfinite(emu_.cycle_jitter_s))
    throw InvalidArgument("cycle_jitter_s", "cycle_jitter_s must be >= 0");
  NewState();
}

void EmulatedStaubliController::Check(const MotionProgram& program) const {
  ValidateProgram(program);
  const std::size_t n = program.q.size();
  const bool external = !program.external_rad.empty();
  if (external != axis_.has_value())
    throw InvalidArgument(
        "external_rad",
        name_ + (external ? ": the program drives an external axis the "
                            "controller does not have"
                          : ": the program must carry the controller's "
                            "external axis (external_rad)"));
  for (std::size_t i = 0; i < n && external; ++i) {
    const double x = program.external_rad[i];
    if (!(x >= axis_->min_rad - kinematics::kLimitToleranceRad &&
          x <= axis_->max_rad + kinematics::kLimitToleranceRad)) {
      std::ostringstream msg;
      msg << name_ << ": waypoint " << i << " puts the external axis at " << x
          << " rad, outside its limits [" << axis_->min_rad << ", "
          << axis_->max_rad << "] rad";
      throw Infeasible("external_rad[" + std::to_string(i) + "]", msg.str());
    }
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!kinematics::WithinLimits(model_, program.q[i])) {
      const std::string field = "q[" + std::to_string(i) + "]";
      throw Infeasible(field, name_ + ": waypoint " + std::to_string(i) +
                                  " is outside the " + model_.name +
                                  " joint limits");
    }
  }
  for (std::size_t i = 0; i + 1 < n; ++i) {
    CheckSegmentAxisSpeeds(name_, model_, external ? &*axis_ : nullptr, i,
                           program.q[i], program.q[i + 1],
                           external ? program.external_rad[i] : 0.0,
                           external ? program.external_rad[i + 1] : 0.0,
                           program.s_mm[i + 1] - program.s_mm[i],
                           program.segment_speed_mm_per_s[i]);
  }
}

void EmulatedStaubliController::DropWindow() {
  if (window_) window_->RemoveReader(reader_);
  window_.reset();
  reader_ = -1;
}

void EmulatedStaubliController::Load(const MotionProgram& program) {
  Check(program);
  DropWindow();
  if (!(shared_ && program_.get() == &program)) {
    program_ = std::make_shared<const MotionProgram>(program);
    shared_ = false;
    timing_built_ = false;
  }
  Reset();
}

void EmulatedStaubliController::Load(
    std::shared_ptr<const MotionProgram> program, const TimingLaw* timing) {
  if (!program)
    throw InvalidArgument("program", name_ + ": no program to load");
  Check(*program);
  DropWindow();
  if (timing && !timing->HasPathOf(*program))
    throw InvalidArgument(
        "timing", name_ + ": the timing law (" +
                      std::to_string(timing->waypoints()) +
                      " waypoints) is not of the program's path (" +
                      std::to_string(program->q.size()) + " waypoints)");
  if (!(shared_ && program_ == program)) {
    program_ = std::move(program);
    shared_ = true;
    timing_built_ = false;
  }
  if (timing && !(timing_built_ && timing_.SharesProfileWith(*timing))) {
    timing_ = *timing;
    timing_built_ = true;
  }
  Reset();
}

namespace {

bool SameModel(const kinematics::OpwModel& a, const kinematics::OpwModel& b) {
  return a.name == b.name && a.q_min_rad == b.q_min_rad &&
         a.q_max_rad == b.q_max_rad &&
         a.max_speed_rad_per_s == b.max_speed_rad_per_s;
}

}  // namespace

void EmulatedStaubliController::Load(std::shared_ptr<ProgramWindow> window,
                                     ProgramArm arm) {
  if (!window)
    throw InvalidArgument("program", name_ + ": no program window to load");
  const PlannedMotion& kin = window->kinematics();
  const bool master = arm == ProgramArm::kMaster;
  if (!SameModel(master ? kin.master_model : kin.slave_model, model_))
    throw InvalidArgument(
        "program", name_ + ": the program window was checked for the " +
                       (master ? kin.master_model : kin.slave_model).name +
                       ", not this controller's " + model_.name);
  const bool external = master && kin.positioner.has_value();
  if (external != axis_.has_value() ||
      (external &&
       (kin.positioner->min_rad != axis_->min_rad ||
        kin.positioner->max_rad != axis_->max_rad ||
        kin.positioner->max_speed_rad_per_s != axis_->max_speed_rad_per_s)))
    throw InvalidArgument("program",
                          name_ +
                              ": the program window's external axis is "
                              "not the controller's");
  program_.reset();
  shared_ = false;
  timing_ = TimingLaw();
  timing_built_ = false;
  DropWindow();
  window_ = std::move(window);
  arm_ = arm;
  reader_ = window_->AddReader();
  Reset();
}

void EmulatedStaubliController::Reset() {
  const std::size_t n = waypoints();
  if (!window_ && !timing_built_) {
    timing_ = TimingLaw(*program_);
    timing_built_ = true;
  }
  loaded_ = true;
  started_ = stopped_ = false;
  pauses_.clear();
  fault_cycle_ = -1;
  // Before the throw below: a failed Load still leaves the new program
  // loaded. tau_fault_ is read only once Start has set a fault cycle.
  NewState();
  if (emu_.stop_at_waypoint >= 0) {
    if (emu_.stop_at_waypoint >= static_cast<int>(n))
      throw InvalidArgument(
          "stop_at_waypoint",
          "stop_at_waypoint " + std::to_string(emu_.stop_at_waypoint) +
              " is beyond the program's " + std::to_string(n) + " waypoints");
    const auto stop = static_cast<std::size_t>(emu_.stop_at_waypoint);
    tau_fault_ = window_ ? window_->TimeAtWaypoint(stop)
                         : timing_.TimeAtWaypoint(emu_.stop_at_waypoint);
  }
}

void EmulatedStaubliController::Start(double t_s) {
  if (!loaded_) throw Infeasible("program", name_ + ": no program loaded");
  started_ = true;
  t_start_ = t_s;
  stopped_ = false;
  pauses_.clear();
  fault_cycle_ = FaultCycle();
  NewState();
}

void EmulatedStaubliController::Pause(double t_s) {
  if (!started_ || (!pauses_.empty() && std::isinf(pauses_.back().second)))
    return;
  pauses_.emplace_back(t_s, std::numeric_limits<double>::infinity());
  NewState();
}

void EmulatedStaubliController::Resume(double t_s) {
  if (pauses_.empty() || !std::isinf(pauses_.back().second)) return;
  pauses_.back().second = std::max(t_s, pauses_.back().first);
  fault_cycle_ = FaultCycle();
  NewState();
}

void EmulatedStaubliController::Stop(double t_s) {
  if (!started_ || stopped_) return;
  stopped_ = true;
  t_stop_ = t_s;
  NewState();
}

double EmulatedStaubliController::ProgramTime(std::int64_t k) const {
  if (k < 0) return 0.0;
  const double t_k = t_start_ + static_cast<double>(k) * emu_.cycle_s;
  const double paused = PausedAt(t_k);
  double jitter = 0.0;
  if (emu_.cycle_jitter_s > 0.0) {
    const double z = std::abs(StandardNormal(NoiseKey(
        emu_.seed, kStreamCycleJitter, static_cast<std::uint64_t>(k))));
    jitter = std::min(z, kMaxJitterSigmas) * emu_.cycle_jitter_s;
  }
  const double tau = static_cast<double>(k) * emu_.cycle_s -
                     emu_.start_latency_s - jitter - paused;
  return std::clamp(tau, 0.0, Duration());
}

double EmulatedStaubliController::PausedAt(double t_k) const {
  double paused = 0.0;
  for (const auto& [b, e] : pauses_) {
    if (t_k > b) paused += std::min(t_k, e) - b;
  }
  return paused;
}

std::int64_t EmulatedStaubliController::FaultCycle() const {
  if (emu_.stop_at_waypoint < 0) return -1;
  double closed = 0.0;
  for (const auto& [b, e] : pauses_) {
    if (std::isinf(e)) return -1;
    closed += e - b;
  }
  std::int64_t k = std::max<std::int64_t>(
      0, static_cast<std::int64_t>(std::floor(
             (tau_fault_ + emu_.start_latency_s + closed) / emu_.cycle_s)) -
             2);
  while (ProgramTime(k) < tau_fault_) ++k;
  return k;
}

void EmulatedStaubliController::NewState() {
  state_id_ = g_last_state_id.fetch_add(1, std::memory_order_relaxed) + 1;
}

double EmulatedStaubliController::SetpointPath(std::int64_t k) const {
  SetpointMemo& memo = t_setpoints;
  for (const SetpointMemo::Entry& e : memo.entries) {
    if (e.state == state_id_ && e.k == k) return e.s;
  }
  const double s = ComputeSetpointPath(k);
  memo.entries[memo.next++ % SetpointMemo::kEntries] = {state_id_, k, s};
  return s;
}

std::int64_t EmulatedStaubliController::StopCycle() const {
  return static_cast<std::int64_t>(
      std::ceil((t_stop_ - t_start_) / emu_.cycle_s - 1e-9));
}

double EmulatedStaubliController::ComputeSetpointPath(std::int64_t k) const {
  if (stopped_) k = std::min(k, std::max<std::int64_t>(StopCycle(), 0));
  if (fault_cycle_ >= 0 && k >= fault_cycle_) return LawPathAt(tau_fault_);
  return LawPathAt(ProgramTime(k));
}

double EmulatedStaubliController::LawPathAt(double tau) const {
  return window_ ? window_->PathAt(reader_, tau) : timing_.PathAt(tau);
}

double EmulatedStaubliController::Duration() const {
  return window_ ? window_->duration_s() : timing_.duration_s();
}

double EmulatedStaubliController::LastPath() const {
  return window_ ? window_->last_path_mm() : program_->s_mm.back();
}

std::size_t EmulatedStaubliController::waypoints() const {
  if (window_) return window_->waypoints();
  return program_ ? program_->q.size() : 0;
}

Joints EmulatedStaubliController::WaypointJoints(std::size_t i) const {
  if (!window_) return program_->q[i];
  const StreamedWaypoint& w = window_->at(i);
  return arm_ == ProgramArm::kMaster ? w.q_master : w.q_slave;
}

double EmulatedStaubliController::WaypointExternal(std::size_t i) const {
  if (!window_)
    return program_->external_rad.empty() ? 0.0 : program_->external_rad[i];
  return arm_ == ProgramArm::kMaster ? window_->at(i).external_rad : 0.0;
}

double EmulatedStaubliController::WaypointPath(std::size_t i) const {
  return window_ ? window_->at(i).s_mm : program_->s_mm[i];
}

ProgramPosition EmulatedStaubliController::PositionAtPath(double s) const {
  return window_ ? window_->PositionAtPath(reader_, s)
                 : timing_.PositionAtPath(s);
}

std::size_t EmulatedStaubliController::UpperBoundPath(double s,
                                                      std::size_t hint) const {
  return window_ ? window_->UpperBoundPath(reader_, s)
                 : UpperBoundFrom(program_->s_mm, s, hint);
}

void EmulatedStaubliController::ReleaseBefore(double t_s) {
  if (!window_ || !started_) return;
  // The earliest program time a lookup at t_s or later can ask for: the
  // cycle three before t_s's (the board looks back up to one), less the
  // start latency, the largest jitter and the pauses by then, and one more
  // cycle against rounding; the fault's time once there is one.
  auto k =
      static_cast<std::int64_t>(std::floor((t_s - t_start_) / emu_.cycle_s)) -
      3;
  if (stopped_) k = std::min(k, StopCycle());
  if (k < 0) return;
  const double t_k = t_start_ + static_cast<double>(k) * emu_.cycle_s;
  double tau = static_cast<double>(k - 1) * emu_.cycle_s -
               emu_.start_latency_s - kMaxJitterSigmas * emu_.cycle_jitter_s -
               PausedAt(t_k);
  if (fault_cycle_ >= 0) tau = std::min(tau, tau_fault_);
  if (tau <= 0.0) return;
  window_->Release(reader_, tau);
}

double EmulatedStaubliController::PathAtTime(double t_s) const {
  if (!loaded_) return 0.0;
  if (!started_ || t_s <= t_start_)
    return window_ ? 0.0 : program_->s_mm.front();
  const double x = (t_s - t_start_) / emu_.cycle_s;
  const auto k = static_cast<std::int64_t>(std::floor(x));
  const double f = x - static_cast<double>(k);
  const double a = SetpointPath(k);
  return f == 0.0 ? a : a + f * (SetpointPath(k + 1) - a);
}

Joints EmulatedStaubliController::EncoderJoints(double t_s) const {
  if (!loaded_) return Joints::Zero();
  if (!window_) return timing_.JointsAtPath(*program_, PathAtTime(t_s));
  return window_->JointsAt(arm_,
                           window_->PositionAtPath(reader_, PathAtTime(t_s)));
}

double EmulatedStaubliController::EncoderExternal(double t_s) const {
  if (!loaded_) return 0.0;
  if (!window_) return timing_.ExternalAtPath(*program_, PathAtTime(t_s));
  if (arm_ != ProgramArm::kMaster || !window_->kinematics().positioner)
    return 0.0;
  return window_->ExternalAt(window_->PositionAtPath(reader_, PathAtTime(t_s)));
}

int EmulatedStaubliController::LineOutput(double t_s) const {
  if (!loaded_) return -1;
  const double s = PathAtTime(t_s);
  if (s >= LastPath()) return -1;
  const int segment = PositionAtPath(s).segment;
  return window_ ? window_->at(static_cast<std::size_t>(segment)).line_output
                 : program_->line_output[segment];
}

double EmulatedStaubliController::MotionEndS() const {
  if (!started_) return std::numeric_limits<double>::infinity();
  if (fault_cycle_ >= 0)
    return t_start_ + static_cast<double>(fault_cycle_) * emu_.cycle_s;
  if (stopped_) return t_stop_ + emu_.cycle_s;
  double closed = 0.0;
  for (const auto& [b, e] : pauses_) {
    if (std::isinf(e)) return std::numeric_limits<double>::infinity();
    closed += e - b;
  }
  const double lag =
      emu_.start_latency_s + closed + kMaxJitterSigmas * emu_.cycle_jitter_s;
  return t_start_ + std::ceil((Duration() + lag) / emu_.cycle_s) * emu_.cycle_s;
}

ControllerStatus EmulatedStaubliController::Status(double t_s) const {
  ControllerStatus st;
  if (!loaded_) return st;
  st.state = ControllerState::kLoaded;
  st.position = PositionAtPath(PathAtTime(t_s));
  if (!started_ || t_s < t_start_) return st;
  const auto k =
      static_cast<std::int64_t>(std::floor((t_s - t_start_) / emu_.cycle_s));
  if (fault_cycle_ >= 0 && k >= fault_cycle_) {
    st.state = ControllerState::kFaulted;
    st.fault_time_s =
        t_start_ + static_cast<double>(fault_cycle_) * emu_.cycle_s;
    st.fault = name_ + ": emergency stop at program point " +
               std::to_string(emu_.stop_at_waypoint);
    return st;
  }
  if (stopped_ && t_s >= t_stop_) {
    st.state = ControllerState::kStopped;
    return st;
  }
  for (const auto& [b, e] : pauses_) {
    if (t_s >= b && t_s < e) {
      st.state = ControllerState::kPaused;
      return st;
    }
  }
  st.state = t_s >= MotionEndS() ? ControllerState::kFinished
                                 : ControllerState::kRunning;
  return st;
}

}  // namespace utcell::hw
