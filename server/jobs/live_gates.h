#pragma once

// Every record's gate as the acquisition measured it (StoringSink, on the
// acquisition's workers), kept in a spill file for the imaging stage, which
// then reads 32 bytes a record instead of reading and decoding every stored
// record a second time.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <vector>

#include "engine/imaging/gate.h"
#include "hw/acquisition.h"
#include "server/jobs/spill_file.h"

namespace utcell::jobs {

/// What makes the gate of a record: the gate and how the record's samples
/// are read (as imaging::ApplyGate takes them, with full scale as the 0 dB
/// reference).
struct LiveGateSettings {
  imaging::Gate gate;
  double start_us = 0.0;
  double rate_mhz = 1.0;
  int full_scale = 2047;
  std::size_t samples = 0;  ///< a record's
};

/// True when both give the same gate results on the same samples: every
/// member equal, the doubles bit for bit.
bool SameGateSettings(const LiveGateSettings& a, const LiveGateSettings& b);

/// One record with an A-scan, as the imaging grids it: its (u, v) and its
/// gate's peak amplitude (dB re full scale) and time of flight.
struct LiveGate {
  double u_mm = 0.0;
  double v_mm = 0.0;
  double amplitude_db = 0.0;
  double tof_us = 0.0;
};

/// The gates of a chunk of consecutive records (GateChunk).
struct LiveGateChunk {
  std::vector<LiveGate> gates;  ///< its records with an A-scan, in order
  std::int64_t skipped = 0;     ///< its records without one
  bool complete = true;         ///< false when a record lacked its samples
};

/// The gate results of the records with an A-scan (hw::Record::has_ascan)
/// into `out` (cleared first). `samples` holds settings.samples per record,
/// record after record; a record past its end leaves `out` incomplete.
/// Throws as imaging::ApplyGate. Thread-safe.
void GateChunk(const LiveGateSettings& settings,
               std::span<const hw::Record> records,
               std::span<const std::int16_t> samples, LiveGateChunk& out);

/// The gates of a scan's records from its first one, appended a chunk at a
/// time in record order into an unnamed spill file (32 bytes a record with
/// an A-scan, nothing in memory per record). Complete while every chunk
/// came in order and whole and every write succeeded; once not, it stays
/// not (the imaging then decodes the stored records). Not thread-safe.
class LiveGates {
 public:
  /// An empty spill file in `directory`. Throws std::system_error when the
  /// file cannot be made.
  LiveGates(const std::filesystem::path& directory,
            const LiveGateSettings& settings);

  const LiveGateSettings& settings() const { return settings_; }

  /// Appends the gates of records [first_record, first_record + records):
  /// `chunk` must follow the records appended so far (first_record ==
  /// records()) and be complete, or the spill is incomplete from then on,
  /// as it is when the write fails (a full disk). Never throws.
  void Append(std::int64_t first_record, std::int64_t records,
              const LiveGateChunk& chunk) noexcept;
  /// Makes the spill incomplete (its last records were rolled back).
  void Invalidate() noexcept { complete_ = false; }

  /// True when the spill holds every one of the scan's first `records`
  /// records and no other, gated with `settings`.
  bool Covers(std::int64_t records, const LiveGateSettings& settings) const;

  std::int64_t records() const { return records_; }
  std::int64_t gated() const { return gated_; }
  std::int64_t skipped() const { return records_ - gated_; }

  /// Calls `visit` with the gates in record order, at most `block` at a
  /// time (one buffer of them in memory). Throws std::system_error when the
  /// file cannot be read.
  void ForEach(const std::function<void(std::span<const LiveGate>)>& visit,
               std::size_t block = kReadBlock) const;

  /// The gates ForEach reads at a time by default.
  static constexpr std::size_t kReadBlock = 8192;

 private:
  LiveGateSettings settings_;
  SpillFile file_;
  std::int64_t records_ = 0;
  std::int64_t gated_ = 0;
  bool complete_ = true;
};

}  // namespace utcell::jobs
