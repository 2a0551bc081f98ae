#include "server/jobs/live_gates.h"

#include <algorithm>
#include <bit>
#include <system_error>
#include <type_traits>

namespace utcell::jobs {
namespace {

// The spill file holds the gates' bytes as they are in memory.
static_assert(std::is_trivially_copyable_v<LiveGate>);
static_assert(sizeof(LiveGate) == 4 * sizeof(double));

bool SameBits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

}  // namespace

bool SameGateSettings(const LiveGateSettings& a, const LiveGateSettings& b) {
  return SameBits(a.gate.start_us, b.gate.start_us) &&
         SameBits(a.gate.length_us, b.gate.length_us) &&
         SameBits(a.gate.threshold_percent_fsh, b.gate.threshold_percent_fsh) &&
         SameBits(a.start_us, b.start_us) && SameBits(a.rate_mhz, b.rate_mhz) &&
         a.full_scale == b.full_scale && a.samples == b.samples;
}

void GateChunk(const LiveGateSettings& settings,
               std::span<const hw::Record> records,
               std::span<const std::int16_t> samples, LiveGateChunk& out) {
  out.gates.clear();
  out.skipped = 0;
  out.complete = true;
  const std::size_t n = settings.samples;
  for (std::size_t i = 0; i < records.size(); ++i) {
    const hw::Record& r = records[i];
    if (!r.has_ascan()) {
      ++out.skipped;
      continue;
    }
    if ((i + 1) * n > samples.size()) {
      out.complete = false;
      return;
    }
    const imaging::GateResult g =
        imaging::ApplyGate(settings.gate,
                           {samples.subspan(i * n, n), settings.start_us,
                            settings.rate_mhz, settings.full_scale},
                           settings.full_scale);
    out.gates.push_back({r.u_mm, r.v_mm, g.amplitude_db, g.tof_us});
  }
}

LiveGates::LiveGates(const std::filesystem::path& directory,
                     const LiveGateSettings& settings)
    : settings_(settings), file_(directory) {}

void LiveGates::Append(std::int64_t first_record, std::int64_t records,
                       const LiveGateChunk& chunk) noexcept {
  if (!complete_) return;
  if (first_record != records_ || !chunk.complete ||
      static_cast<std::int64_t>(chunk.gates.size()) + chunk.skipped !=
          records) {
    complete_ = false;
    return;
  }
  try {
    file_.Append(std::as_bytes(std::span<const LiveGate>(chunk.gates)));
  } catch (const std::exception&) {
    complete_ = false;
    return;
  }
  records_ += records;
  gated_ += static_cast<std::int64_t>(chunk.gates.size());
}

bool LiveGates::Covers(std::int64_t records,
                       const LiveGateSettings& settings) const {
  return complete_ && records_ == records &&
         SameGateSettings(settings_, settings);
}

void LiveGates::ForEach(
    const std::function<void(std::span<const LiveGate>)>& visit,
    std::size_t block) const {
  block = std::max<std::size_t>(block, 1);
  std::vector<LiveGate> buffer(
      std::min(block, static_cast<std::size_t>(gated_)));
  for (std::size_t done = 0; done < static_cast<std::size_t>(gated_);) {
    const std::size_t n =
        std::min(block, static_cast<std::size_t>(gated_) - done);
    file_.ReadAt(done * sizeof(LiveGate),
                 std::as_writable_bytes(std::span<LiveGate>(buffer.data(), n)));
    visit(std::span<const LiveGate>(buffer.data(), n));
    done += n;
  }
}

}  // namespace utcell::jobs
