#pragma once

// Interfaces of the cell's devices, as the acquisition loop drives them. The
// emulators (emulated_*.h) implement them; a real driver (Stäubli VAL3 socket
// server, the laboratory's position board, a 5077PR on RS-232, an AL12250)
// would implement the same calls. Times are seconds on the cell's shared clock
// (hw/clock.h), measured from the common start.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hw/motion.h"
#include "hw/streamed_program.h"

namespace utcell::hw {

// --- robot controllers
// --------------------------------------------------------

enum class ControllerState : std::uint8_t {
  kIdle,    ///< no program
  kLoaded,  ///< program downloaded, not started
  kRunning,
  kPaused,
  kFinished,  ///< reached the program's last waypoint
  kStopped,   ///< stopped by the upper computer
  kFaulted,   ///< stopped by a fault (see ControllerStatus::fault)
};

std::string_view ToString(ControllerState state);

struct ControllerStatus {
  ControllerState state = ControllerState::kIdle;
  std::string fault;          ///< set in kFaulted
  double fault_time_s = 0.0;  ///< when the fault happened
  ProgramPosition position;   ///< setpoint position along the program
};

/// A robot controller executing a downloaded joint-trajectory program.
class RobotController {
 public:
  virtual ~RobotController() = default;
  virtual std::string_view name() const = 0;
  /// Interpolation (system) cycle, s (Stäubli: 0.004).
  virtual double cycle_s() const = 0;
  /// Downloads a program; throws utcell::InvalidArgument / Infeasible when it
  /// is malformed or violates the arm's limits. State → kLoaded.
  virtual void Load(const MotionProgram& program) = 0;
  /// Loads `arm`'s program of a window the cell's two controllers share
  /// (hw/streamed_program.h): the controller takes the waypoints as it
  /// needs them and lets the window drop them once passed (ReleaseBefore),
  /// as a controller fed by a streaming interface does. State → kLoaded.
  /// The default throws utcell::InvalidArgument("program"): the controller
  /// takes whole programs only.
  virtual void Load(std::shared_ptr<ProgramWindow> window, ProgramArm arm);
  /// Starts the motion at time t_s. Throws utcell::Infeasible unless loaded.
  virtual void Start(double t_s) = 0;
  virtual void Pause(double t_s) = 0;
  virtual void Resume(double t_s) = 0;
  /// Stops the motion (the arm holds where it is). Never throws.
  virtual void Stop(double t_s) = 0;
  /// State at time t_s (t_s nondecreasing between calls).
  virtual ControllerStatus Status(double t_s) const = 0;
  /// Joint encoder readout at time t_s (rad).
  virtual Joints EncoderJoints(double t_s) const = 0;
  /// Encoder readout of the external (7th) axis at time t_s (rad): the
  /// positioner on the master; 0 for a controller without one.
  virtual double EncoderExternal(double t_s) const = 0;
  /// The program's digital output word at t_s (MotionProgram::line_output).
  virtual int LineOutput(double t_s) const = 0;
  /// No call will ask about a time before t_s again (the acquisition loop has
  /// passed it): a controller that streams its program may drop what lies
  /// behind. The default does nothing.
  virtual void ReleaseBefore(double /*t_s*/) {}
};

// --- position acquisition board ---------------------------------------------

struct BoardSettings {
  /// Trigger every this much master TCP path relative to the part (in W).
  double increment_mm = 0.5;
  double sample_rate_hz = 10000.0;  ///< position sampling rate
};

/// One trigger of the board: the position data it sends with the pulse.
struct TriggerEvent {
  std::uint64_t sequence = 0;        ///< trigger number since Arm, 0-based
  double time_s = 0.0;               ///< board time stamp (a sample instant)
  Joints q_master = Joints::Zero();  ///< encoder readings at time_s
  Joints q_slave = Joints::Zero();
  /// The positioner (master external axis) encoder at time_s (rad).
  double positioner_rad = 0.0;
  ProgramPosition master_position;  ///< the master's program position
  int line = -1;                    ///< gate (line output word) value
  /// Increments that fell between two board samples and were merged into this
  /// trigger (the increment needs more than the board's sampling rate).
  int merged_increments = 0;
  /// False when the trigger pulse did not reach the pulser (a missed
  /// trigger): the position is sent, no A-scan is taken.
  bool pulse_delivered = true;
  /// The probes' (tools') poses in W at these joints and positioner angle,
  /// without any emulated encoder noise, as MasterToolPose / SlaveToolPose
  /// of the scan's motion give them; null when not computed. A digitizer set
  /// up with that motion's kinematics may use them instead of computing the
  /// same poses again (the acquisition computes them for every record).
  const Eigen::Isometry3d* X_WTM = nullptr;
  const Eigen::Isometry3d* X_WTS = nullptr;
};

/// The position-triggered acquisition board: samples the master's encoders
/// (joints and the positioner axis), computes the TCP path length relative to
/// the part, and triggers at every increment while the gate (the master's
/// line output) is on.
class PositionBoard {
 public:
  virtual ~PositionBoard() = default;
  virtual double max_sample_rate_hz() const = 0;  ///< 10 kHz
  virtual double min_increment_mm() const = 0;    ///< 0.1 mm
  /// Throws utcell::InvalidArgument("increment_mm" / "sample_rate_hz").
  virtual void Configure(const BoardSettings& settings) = 0;
  /// Starts sampling at t_s (the common start of motion and acquisition).
  virtual void Arm(double t_s) = 0;
  /// Processes every board sample up to and including until_s and appends the
  /// triggers it produced to *out. Returns how many it appended.
  virtual int Poll(double until_s, std::vector<TriggerEvent>* out) = 0;
};

// --- pulser-receiver and digitizer ------------------------------------------

struct PulserSettings {
  double voltage_v = 200.0;    ///< 100–400 V (5077PR)
  double damping_ohm = 200.0;  ///< 50–500 Ω
  double gain_db = 20.0;   ///< receiver gain, −20..100 dB (the model's range)
  double prf_hz = 5000.0;  ///< highest pulse repetition frequency accepted
};

class Pulser {
 public:
  virtual ~Pulser() = default;
  virtual double max_prf_hz() const = 0;  ///< 5 kHz (5077PR)
  /// Throws utcell::InvalidArgument("voltage_v" / "damping_ohm" / "gain_db" /
  /// "prf_hz").
  virtual void Configure(const PulserSettings& settings) = 0;
  virtual const PulserSettings& settings() const = 0;
  /// External trigger at t_s; false (no pulse) when it comes sooner than 1/PRF
  /// after the previous pulse.
  virtual bool Fire(double t_s) = 0;
};

struct DigitizerSettings {
  double sample_rate_mhz = 50.0;  ///< up to 250 MS/s (AL12250)
  double record_length_us = 20.0;
  double delay_us = 0.0;  ///< time of sample 0 after the trigger
};

/// What one acquisition reports besides the samples.
struct AcquisitionInfo {
  bool saturated = false;
  int saturated_samples = 0;
  std::int16_t min_count = 0;
  std::int16_t max_count = 0;
  bool signal = true;  ///< false when no through-transmitted signal arrived
};

class Digitizer {
 public:
  virtual ~Digitizer() = default;
  virtual double max_sample_rate_mhz() const = 0;  ///< 250
  virtual int bits() const = 0;                    ///< 12
  /// Throws utcell::InvalidArgument("sample_rate_mhz" / "record_length_us" /
  /// "delay_us").
  virtual void Configure(const DigitizerSettings& settings) = 0;
  virtual int record_samples() const = 0;
  /// Acquires the record of a trigger into out (size record_samples()).
  virtual AcquisitionInfo Acquire(const TriggerEvent& trigger,
                                  std::span<std::int16_t> out) = 0;
  /// True when Acquire may run on several threads at once for different
  /// triggers, each record depending on its trigger alone (not on the order
  /// of the calls): the acquisition loop then spreads the records over its
  /// worker threads. Otherwise Acquire is called from one thread at a time,
  /// in trigger order.
  virtual bool concurrent_acquire() const { return false; }
};

}  // namespace utcell::hw
