#pragma once

// The cell's shared clock. The emulators compute everything from the cell
// timeline (board sample instants, controller cycles), never from the clock,
// so the clock only paces the acquisition loop: FastClock runs as fast as the
// computation allows, RealtimeClock waits for wall time; both give the same
// records.

#include <chrono>

namespace utcell::hw {

class Clock {
 public:
  virtual ~Clock() = default;
  /// Seconds since the clock was created.
  virtual double NowS() const = 0;
  /// Returns once NowS() >= t_s.
  virtual void SleepUntilS(double t_s) = 0;
};

/// Simulated time: SleepUntilS jumps there at once. Not thread-safe.
class FastClock final : public Clock {
 public:
  double NowS() const override { return now_s_; }
  void SleepUntilS(double t_s) override;

 private:
  double now_s_ = 0.0;
};

/// Wall time (std::chrono::steady_clock), optionally sped up by `rate`
/// (cell seconds per wall second, > 0; throws utcell::InvalidArgument("rate")).
class RealtimeClock final : public Clock {
 public:
  explicit RealtimeClock(double rate = 1.0);
  double NowS() const override;
  void SleepUntilS(double t_s) override;

 private:
  std::chrono::steady_clock::time_point start_;
  double rate_ = 1.0;
};

}  // namespace utcell::hw
