#include "hw/emulation.h"

#include <cmath>
#include <sstream>

#include "engine/core/errors.h"

namespace utcell::hw {
namespace {

void NonNegative(const char* field, double v) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    std::ostringstream msg;
    msg << field << " = " << v << " must be a finite number >= 0";
    throw InvalidArgument(field, msg.str());
  }
}

}  // namespace

void ValidateEmulationOptions(const EmulationOptions& o) {
  NonNegative("sync_offset_ms", o.sync_offset_ms);
  NonNegative("sync_jitter_ms", o.sync_jitter_ms);
  NonNegative("position_noise_mm", o.position_noise_mm);
  if (!(o.missed_trigger_rate >= 0.0 && o.missed_trigger_rate <= 1.0)) {
    std::ostringstream msg;
    msg << "missed_trigger_rate = " << o.missed_trigger_rate
        << " must lie in [0, 1]";
    throw InvalidArgument("missed_trigger_rate", msg.str());
  }
  if (!std::isfinite(o.gain_drift_db))
    throw InvalidArgument("gain_drift_db", "gain_drift_db must be finite");
  if (o.controller_stop_at_point && *o.controller_stop_at_point < 0)
    throw InvalidArgument("controller_stop_at_point",
                          "controller_stop_at_point must be >= 0");
  if (o.noise_db && !(*o.noise_db <= 0.0 && *o.noise_db >= -120.0))
    throw InvalidArgument("noise_db",
                          "noise_db is relative to full scale and must lie "
                          "in [-120, 0] dB");
}

std::unique_ptr<Clock> MakeClock(ClockKind kind) {
  if (kind == ClockKind::kRealtime) return std::make_unique<RealtimeClock>();
  return std::make_unique<FastClock>();
}

EmulatedCell::EmulatedCell(EmulatedCellConfig config)
    : config_(std::move(config)),
      source_(std::make_shared<VectorPointSource>(
          std::move(config_.motion.points))) {
  config_.motion.points.clear();
  Init();
}

EmulatedCell::EmulatedCell(EmulatedCellConfig config,
                           std::shared_ptr<PointSource> points)
    : config_(std::move(config)), source_(std::move(points)) {
  if (!source_ || !config_.motion.points.empty())
    throw InvalidArgument("points",
                          "the cell's points come from its point source alone");
  Init();
}

void EmulatedCell::Init() {
  const EmulationOptions& e = config_.emulation;
  ValidateEmulationOptions(e);
  survey_ = SurveyPrograms(config_.motion, config_.limits, *source_);
  if (e.controller_stop_at_point &&
      static_cast<std::size_t>(*e.controller_stop_at_point) >=
          survey_.waypoints) {
    throw InvalidArgument("controller_stop_at_point",
                          "controller_stop_at_point " +
                              std::to_string(*e.controller_stop_at_point) +
                              " is beyond the plan's " +
                              std::to_string(survey_.waypoints) + " points");
  }
  ControllerEmulation me;
  me.seed = e.seed;
  me.stop_at_waypoint = e.controller_stop_at_point.value_or(-1);
  me.cycle_s = config_.controller_cycle_s;
  ControllerEmulation se;
  se.cycle_s = config_.controller_cycle_s;
  se.seed = e.seed ^ 0x51a7e5ULL;
  se.start_latency_s = 1e-3 * e.sync_offset_ms;
  se.cycle_jitter_s = 1e-3 * e.sync_jitter_ms;
  master_ = std::make_unique<EmulatedStaubliController>(
      "master", config_.motion.master_model, me, config_.motion.positioner);
  slave_ = std::make_unique<EmulatedStaubliController>(
      "slave", config_.motion.slave_model, se);
  board_ = std::make_unique<EmulatedPositionBoard>(
      master_.get(), slave_.get(),
      BoardKinematics{config_.motion.master_model, config_.motion.X_WM,
                      config_.motion.X_FMTM, config_.motion.positioner},
      BoardEmulation{e.seed, e.missed_trigger_rate});
  pulser_ = std::make_unique<EmulatedPulser>();
  DigitizerEmulation de;
  de.seed = e.seed;
  de.position_noise_mm = e.position_noise_mm;
  de.gain_drift_db = e.gain_drift_db;
  de.drift_duration_s = std::max(planned_duration_s(), 1e-3);
  de.noise_db = e.noise_db;
  const PlannedMotion& m = config_.motion;
  digitizer_ = std::make_unique<EmulatedDigitizer>(
      pulser_.get(),
      ProbeKinematics{m.master_model, m.slave_model, m.X_WM, m.X_WS, m.X_FMTM,
                      m.X_FSTS, m.positioner},
      config_.scene, de);
  job_.motion = &config_.motion;
  // The digitizer's ProbeKinematics above are the motion's own.
  job_.digitizer_shares_motion = true;
  job_.window = std::make_shared<ProgramWindow>(config_.motion, config_.limits,
                                                source_, survey_);
  job_.board = config_.board;
  job_.pulser = config_.pulser;
  job_.digitizer = config_.digitizer;
  // Reject bad device settings now rather than at Run.
  board_->Configure(config_.board);
  pulser_->Configure(config_.pulser);
  digitizer_->Configure(config_.digitizer);
}

CellDevices EmulatedCell::devices() {
  return {master_.get(), slave_.get(), board_.get(), pulser_.get(),
          digitizer_.get()};
}

TriggerRateCheck EmulatedCell::rate_check() const {
  return CheckTriggerRate(config_.motion.speed_mm_per_s,
                          config_.board.increment_mm,
                          config_.board.sample_rate_hz, config_.pulser.prf_hz);
}

AcquisitionResult EmulatedCell::Run(Clock& clock, RecordSink& sink,
                                    const AcquisitionOptions& options) {
  // A window of its own for each run (a window is run once).
  if (ran_)
    job_.window = std::make_shared<ProgramWindow>(
        config_.motion, config_.limits, source_, survey_);
  ran_ = true;
  return RunAcquisition(devices(), job_, clock, sink, options);
}

}  // namespace utcell::hw
