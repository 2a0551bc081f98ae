#pragma once

// Time stamps for records: RFC 3339, UTC, millisecond precision, from an
// injectable clock so tests can fix the time.

#include <chrono>
#include <functional>
#include <string>

namespace utcell::storage {

/// A source of wall-clock time. Repositories take one so tests can inject a
/// fake.
using Clock = std::function<std::chrono::system_clock::time_point()>;

/// The real clock (std::chrono::system_clock::now).
Clock SystemClock();

/// "2024-05-01T12:34:56.789Z": UTC, milliseconds truncated toward the past.
/// (system_clock counts nanoseconds in 64 bits, so every representable time,
/// 1677–2262, has a four-digit year.)
std::string FormatTimestamp(std::chrono::system_clock::time_point time);

}  // namespace utcell::storage
