#include "storage/clock.h"

#include <cstdio>

namespace utcell::storage {

Clock SystemClock() {
  return [] { return std::chrono::system_clock::now(); };
}

std::string FormatTimestamp(std::chrono::system_clock::time_point time) {
  using namespace std::chrono;
  const sys_time<milliseconds> ms = floor<milliseconds>(time);
  const sys_days day = floor<days>(ms);
  const year_month_day ymd{day};
  const hh_mm_ss<milliseconds> tod{ms - day};
  char buffer[32];
  std::snprintf(
      buffer, sizeof buffer, "%04d-%02u-%02uT%02d:%02d:%02d.%03dZ",
      static_cast<int>(ymd.year()), static_cast<unsigned>(ymd.month()),
      static_cast<unsigned>(ymd.day()), static_cast<int>(tod.hours().count()),
      static_cast<int>(tod.minutes().count()),
      static_cast<int>(tod.seconds().count()),
      static_cast<int>(tod.subseconds().count()));
  return buffer;
}

}  // namespace utcell::storage
