#pragma once

// A clock for tests: starts at a fixed instant and moves only when told to.

#include <chrono>
#include <memory>

#include "storage/clock.h"

namespace utcell::storage::testing {

class FakeClock {
 public:
  /// 2024-05-01T12:00:00.000Z.
  FakeClock()
      : now_(std::make_shared<std::chrono::system_clock::time_point>(
            std::chrono::seconds(1714564800))) {}

  Clock clock() const {
    return [now = now_] { return *now; };
  }
  void Advance(std::chrono::milliseconds step) { *now_ += step; }

 private:
  std::shared_ptr<std::chrono::system_clock::time_point> now_;
};

}  // namespace utcell::storage::testing
