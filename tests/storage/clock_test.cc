#include "storage/clock.h"

#include <gtest/gtest.h>

#include <regex>

namespace utcell::storage {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using std::chrono::system_clock;

TEST(ClockTest, FormatsEpochAsRfc3339WithMilliseconds) {
  EXPECT_EQ(FormatTimestamp(system_clock::time_point{}),
            "1970-01-01T00:00:00.000Z");
}

TEST(ClockTest, FormatsAKnownInstant) {
  // 2024-02-29T23:59:59.123Z = 1709251199 s after the epoch (a leap day).
  const system_clock::time_point t{seconds(1709251199) + milliseconds(123)};
  EXPECT_EQ(FormatTimestamp(t), "2024-02-29T23:59:59.123Z");
}

TEST(ClockTest, TruncatesSubMillisecondsTowardThePast) {
  const system_clock::time_point t{seconds(1) + std::chrono::microseconds(999)};
  EXPECT_EQ(FormatTimestamp(t), "1970-01-01T00:00:01.000Z");
  const system_clock::time_point before{-std::chrono::microseconds(1)};
  EXPECT_EQ(FormatTimestamp(before), "1969-12-31T23:59:59.999Z");
}

TEST(ClockTest, FormatsTheLastRepresentableYears) {
  // 2200-01-01T00:00:00.000Z = 7258118400 s after the epoch.
  const system_clock::time_point t{seconds(7258118400)};
  EXPECT_EQ(FormatTimestamp(t), "2200-01-01T00:00:00.000Z");
}

TEST(ClockTest, SystemClockIsNowAndWellFormed) {
  const auto before = system_clock::now();
  const auto now = SystemClock()();
  const auto after = system_clock::now();
  EXPECT_LE(before, now);
  EXPECT_LE(now, after);
  EXPECT_TRUE(std::regex_match(
      FormatTimestamp(now),
      std::regex(R"(\d{4}-\d{2}-\d{2}T\d{2}:\d{2}:\d{2}\.\d{3}Z)")));
}

}  // namespace
}  // namespace utcell::storage
