#include "hw/clock.h"

#include <cmath>
#include <thread>

#include "engine/core/errors.h"

namespace utcell::hw {

void FastClock::SleepUntilS(double t_s) {
  if (t_s > now_s_) now_s_ = t_s;
}

RealtimeClock::RealtimeClock(double rate)
    : start_(std::chrono::steady_clock::now()), rate_(rate) {
  if (!(rate > 0.0) || !std::isfinite(rate))
    throw InvalidArgument("rate", "rate must be a finite number > 0");
}

double RealtimeClock::NowS() const {
  const std::chrono::duration<double> d =
      std::chrono::steady_clock::now() - start_;
  return d.count() * rate_;
}

void RealtimeClock::SleepUntilS(double t_s) {
  const auto target =
      start_ + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                   std::chrono::duration<double>(t_s / rate_));
  std::this_thread::sleep_until(target);
}

}  // namespace utcell::hw
