#pragma once

// Emulated position acquisition board (seed 000 §2.1): samples the master's
// joint encoders at up to 10 kHz, computes the TCP by forward kinematics,
// integrates the TCP path length and emits a trigger with the position data
// each time the path since the line start reaches the next multiple of the
// increment (down to 0.1 mm), while the gate (the master program's line
// output) is on.
//
// Trigger rules (per board sample n, path P_n, gate g_n, previous gate g):
// - rising gate (g_n ≠ g, g_n ≥ 0): trigger at once; thresholds restart at
//   P_n + increment (the first point of a line);
// - while the gate was on: when P_n passes the next threshold, trigger; when
//   several thresholds fell between two samples (speed / increment above the
//   sampling rate), one trigger is sent and the others are counted as merged;
// - falling gate: a threshold due within half an increment still fires (the
//   last point of a line is reached between two samples).
// Thresholds advance by whole increments (no drift from the sampling), so a
// trigger lies at most one sample's travel past its planned point.
//
// The path is the master TCP's relative to the part, in W: with a positioner
// (the master's external axis) the board reads the axis encoder with the
// joints and turns the TCP into W at the axis angle, so a part turning under
// a still probe triggers at every increment of arc length.
//
// Between knots — the controller's 4 ms cycle instants and the instants it
// passes a waypoint — the path parameter s moves linearly in time, and along
// one program segment the joints (and the positioner) are linear in s. The
// emulator therefore finds the sample at which each threshold or gate change
// falls from the TCP at the knots rather than running FK at 10 kHz; and the
// TCP at a knot inside a segment is interpolated in s between the segment's
// end waypoints, whose FK is computed once per waypoint (FK of joints moving
// linearly over one sampling pitch departs from the chord by well under a
// micrometre). A turning positioner bends the TCP's path in W into an arc:
// over a 0.75 mm segment of a 125 mm radius the chord is shorter than the arc
// by a relative 1.5e-6.

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <vector>

#include "engine/kinematics/opw.h"
#include "hw/devices.h"
#include "hw/emulated_controller.h"

namespace utcell::hw {

inline constexpr double kBoardMaxSampleRateHz = 10000.0;
inline constexpr double kBoardMinIncrementMm = 0.1;

/// What the board needs to compute the master TCP in W from its encoders.
struct BoardKinematics {
  kinematics::OpwModel model;
  /// The master base in W (at positioner angle 0 when `positioner` is set).
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_FT = Eigen::Isometry3d::Identity();
  /// The master's external axis turning the part (see hw/motion.h).
  std::optional<PositionerAxis> positioner;
};

struct BoardEmulation {
  std::uint64_t seed = 0;
  double missed_trigger_rate = 0.0;  ///< probability a pulse is lost, 0–1
};

/// Trigger rate a scan needs against the limits of the board and the pulser.
struct TriggerRateCheck {
  double required_hz = 0.0;     ///< speed / increment
  double board_limit_hz = 0.0;  ///< one trigger per board sample at most
  double prf_limit_hz = 0.0;
  bool exceeds_board = false;  ///< triggers would be merged
  bool exceeds_prf = false;    ///< pulses would be lost
  bool ok() const { return !exceeds_board && !exceeds_prf; }
};

/// Throws utcell::InvalidArgument("speed_mm_per_s" / "increment_mm" /
/// "sample_rate_hz" / "prf_hz") unless all > 0.
TriggerRateCheck CheckTriggerRate(double speed_mm_per_s, double increment_mm,
                                  double sample_rate_hz, double prf_hz);

class EmulatedPositionBoard final : public PositionBoard {
 public:
  /// `master` and `slave` must outlive the board (the master is the emulated
  /// controller, whose program gives the knots); the master's cycle grid is
  /// assumed to start at the Arm time (the upper computer starts both
  /// together). Throws utcell::InvalidArgument("missed_trigger_rate") outside
  /// [0, 1] and from ValidateModel and ValidatePositionerAxis.
  EmulatedPositionBoard(const EmulatedStaubliController* master,
                        const RobotController* slave, BoardKinematics kin,
                        BoardEmulation emulation = {});

  double max_sample_rate_hz() const override { return kBoardMaxSampleRateHz; }
  double min_increment_mm() const override { return kBoardMinIncrementMm; }
  /// increment_mm ≥ 0.1, 0 < sample_rate_hz ≤ 10 kHz.
  void Configure(const BoardSettings& settings) override;
  void Arm(double t_s) override;
  int Poll(double until_s, std::vector<TriggerEvent>* out) override;

  const BoardSettings& settings() const { return settings_; }
  /// Path length of the master TCP in W since Arm up to the last knot (mm).
  double path_mm() const { return p_knot0_; }
  /// Triggers emitted so far and increments merged into them.
  std::uint64_t triggers() const { return sequence_; }
  std::uint64_t merged_increments() const { return merged_; }

 private:
  double SampleTime(std::int64_t n) const;
  double PathAtSample(std::int64_t n) const;
  double NextKnot(double t_a);
  void AdvanceKnot();
  void ProcessSample(std::int64_t n, std::vector<TriggerEvent>* out,
                     int* count);
  void Emit(std::int64_t n, int line, int merged,
            std::vector<TriggerEvent>* out);
  Eigen::Vector3d Tcp(double t_s);
  const Eigen::Vector3d& WaypointTcp(int i);

  const EmulatedStaubliController* master_;
  const RobotController* slave_;
  BoardKinematics kin_;
  BoardEmulation emu_;
  BoardSettings settings_;
  bool armed_ = false;
  double t_arm_ = 0.0;
  double cycle_s_ = 0.004;
  // Current knot interval [t_a, t_b].
  double knot_t_a_ = 0.0;
  double knot_t_b_ = 0.0;
  Eigen::Vector3d p_knot_a_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d p_knot_b_ = Eigen::Vector3d::Zero();
  double p_knot0_ = 0.0;     // path at the interval start
  double knot_len_ = 0.0;    // path over the interval
  std::int64_t n_next_ = 0;  // next sample to process
  int gate_ = -1;
  double next_threshold_ = 0.0;
  std::uint64_t sequence_ = 0;
  std::uint64_t merged_ = 0;
  // TCP in W of the two waypoints last asked for (segment ends).
  struct CachedTcp {
    int waypoint = -1;
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
  };
  CachedTcp tcp_cache_[2];
  // The waypoint NextKnot found last: the next one is the same or the one
  // after it, except after a jump (then a binary search).
  std::size_t next_waypoint_hint_ = 0;
};

}  // namespace utcell::hw
