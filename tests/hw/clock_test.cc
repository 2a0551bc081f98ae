#include "hw/clock.h"

#include <gtest/gtest.h>

#include "engine/core/errors.h"

namespace utcell::hw {
namespace {

TEST(ClockTest, FastClockJumpsAndNeverGoesBack) {
  FastClock c;
  EXPECT_EQ(c.NowS(), 0.0);
  c.SleepUntilS(12.5);
  EXPECT_EQ(c.NowS(), 12.5);
  c.SleepUntilS(3.0);
  EXPECT_EQ(c.NowS(), 12.5);
}

TEST(ClockTest, RealtimeClockReachesTheTarget) {
  RealtimeClock c(10.0);  // 10 cell seconds per wall second
  const double t0 = c.NowS();
  EXPECT_GE(t0, 0.0);
  c.SleepUntilS(t0 + 0.2);
  EXPECT_GE(c.NowS(), t0 + 0.2);
  EXPECT_THROW(RealtimeClock(0.0), InvalidArgument);
  EXPECT_THROW(RealtimeClock(-1.0), InvalidArgument);
}

}  // namespace
}  // namespace utcell::hw
