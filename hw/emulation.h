#pragma once

// The emulated cell: two Stäubli controllers, the position board, the
// pulser-receiver and the digitizer, wired as in seed 000 §2.1 and driven by
// the API's "emulation" block (EmulationOptions).

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hw/acquisition.h"
#include "hw/emulated_board.h"
#include "hw/emulated_controller.h"
#include "hw/emulated_ultrasound.h"

namespace utcell::hw {

enum class ClockKind { kFast, kRealtime };

/// The API's "emulation" block (shared/API.md), in engine units.
struct EmulationOptions {
  ClockKind clock = ClockKind::kFast;
  std::uint64_t seed = 0;
  double sync_offset_ms = 0.0;  ///< slave controller behind the master
  double sync_jitter_ms = 0.0;  ///< σ of a further per-cycle lag
  double position_noise_mm = 0.0;
  double missed_trigger_rate = 0.0;  ///< 0–1
  double gain_drift_db = 0.0;        ///< over the whole scan
  /// The master controller stops (fault) on reaching this plan point.
  std::optional<int> controller_stop_at_point;
  /// Electronic noise relative to full scale (dB, ≤ 0); nullopt: 1 count rms.
  std::optional<double> noise_db;
};

/// Throws utcell::InvalidArgument naming the field ("sync_offset_ms", ...)
/// for negative offsets/jitter/noise, a rate outside [0, 1], a negative stop
/// index, noise_db > 0, non-finite values.
void ValidateEmulationOptions(const EmulationOptions& options);

/// A clock of the kind asked for.
std::unique_ptr<Clock> MakeClock(ClockKind kind);

struct EmulatedCellConfig {
  PlannedMotion motion;
  MotionLimits limits;
  BoardSettings board;  ///< increment = the scan's sampling pitch
  PulserSettings pulser;
  DigitizerSettings digitizer;
  AcousticScene scene;
  EmulationOptions emulation;
};

/// Owns the emulated devices of one scan. Run() once; build a new cell to
/// run again (a resume is a new cell with AcquisitionOptions::start_record).
class EmulatedCell {
 public:
  /// Validates and builds the programs (BuildPrograms) and the devices.
  /// Throws utcell::InvalidArgument / Infeasible from those, and
  /// InvalidArgument("controller_stop_at_point") beyond the plan.
  explicit EmulatedCell(EmulatedCellConfig config);
  // The job and the controllers point into the cell (config, programs).
  EmulatedCell(const EmulatedCell&) = delete;
  EmulatedCell& operator=(const EmulatedCell&) = delete;

  CellDevices devices();
  const ScanJob& job() const { return job_; }
  /// The configuration, except that its motion's points are released once
  /// the programs are built: programs() holds the joints and positioner
  /// angles, track() the (u, v, line) of each point.
  const EmulatedCellConfig& config() const { return config_; }
  const ProgramPair& programs() const { return programs_; }
  const std::vector<SurfaceWaypoint>& track() const { return track_; }
  /// Cell time of the master's program (s), without sync lag.
  double planned_duration_s() const;
  /// Records a fault-free run gives: one per plan point on a line of ≥ 2
  /// points (when the board increment equals the plan's point spacing).
  std::uint64_t expected_records() const;
  /// The scan speed and increment against the board rate and pulser PRF.
  TriggerRateCheck rate_check() const;

  EmulatedStaubliController& master() { return *master_; }
  EmulatedStaubliController& slave() { return *slave_; }
  EmulatedPositionBoard& board() { return *board_; }
  EmulatedPulser& pulser() { return *pulser_; }
  EmulatedDigitizer& digitizer() { return *digitizer_; }

  /// RunAcquisition on this cell's devices and job; the controllers run the
  /// cell's programs in place (no copy per controller).
  AcquisitionResult Run(Clock& clock, RecordSink& sink,
                        const AcquisitionOptions& options = {});

 private:
  EmulatedCellConfig config_;
  ProgramPair programs_;
  std::vector<SurfaceWaypoint> track_;
  // One timing law for both programs: BuildPrograms gives them the same path
  // parameter and speeds. The controllers hold copies that share its profile.
  TimingLaw timing_;
  std::uint64_t expected_records_ = 0;
  ScanJob job_;
  std::unique_ptr<EmulatedStaubliController> master_;
  std::unique_ptr<EmulatedStaubliController> slave_;
  std::unique_ptr<EmulatedPositionBoard> board_;
  std::unique_ptr<EmulatedPulser> pulser_;
  std::unique_ptr<EmulatedDigitizer> digitizer_;
};

}  // namespace utcell::hw
