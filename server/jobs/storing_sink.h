#pragma once

// The scan's records stored as the acquisition delivers them: chunks in
// transactions with the job's checkpoint (hw::RecordSink).

#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <vector>

#include "api/live_scan.h"
#include "engine/imaging/gate.h"
#include "hw/acquisition.h"
#include "server/jobs/live_gates.h"
#include "server/jobs/pipeline.h"
#include "storage/database.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"

namespace utcell::jobs {

/// A chunk encoded for storage on the acquisition's workers.
struct StorableChunk : hw::PreparedChunk {
  storage::EncodedChunk encoded;
  std::vector<api::LiveSample> live;  ///< the records gated (set_live)
  LiveGateChunk gates;                ///< the same, for the imaging (KeepGates)
};

/// Stores the chunks in transactions of about storage::kScanCommitBytes (or
/// what arrived in kCommitAge), with the job's checkpoint, publishes
/// progress (at every chunk, throttled by JobContext::Progress), makes what
/// it committed live (set_live: each record gated, on the acquisition's
/// workers) and turns a stop request into the acquisition's cancel flag.
/// The records' packing and the sample encoding run in Prepare, on the
/// acquisition's workers; Consume, on the sink thread, only writes.
///
/// Why several chunks a transaction: a scan file's commit syncs its journal
/// and the file (storage/scan_file.h, kScanCommitBytes). A chunk is
/// still whole in one transaction, and the checkpoint names the records the
/// transaction stored. On a scan file the checkpoint is the file's own
/// `scans.records_stored`, committed with the chunks; the job's checkpoint in
/// the main database is saved just after and can lag it by one transaction,
/// which a resume reads from the file. A scan in the main database (an
/// in-memory server, a job begun before scan files) commits every chunk, as
/// request handlers would otherwise wait on the open transaction to write.
/// In a scan file, a reader holding a read transaction for longer than the
/// busy timeout would make a commit fail (database_locked); while the job
/// runs the server reads its file only for the live A-scans (one record, or
/// the nearest one: short reads), and the live C-scan comes from memory
/// (set_live), never from the file.
class StoringSink : public hw::RecordSink {
 public:
  /// Transaction size on a scan file: storage::kScanCommitBytes of stored
  /// chunk data, or what arrived in 1 s on a slow (real-time) scan.
  static constexpr std::chrono::milliseconds kCommitAge{1000};

  StoringSink(JobContext& context, storage::Database& scan_db,
              storage::ScanRepository& scans,
              storage::SampleCompression compression, int zstd_level,
              std::int64_t records_total, std::atomic<bool>* cancel)
      : context_(context),
        scan_db_(scan_db),
        scans_(scans),
        compression_(compression),
        zstd_level_(zstd_level),
        total_(records_total),
        cancel_(cancel),
        commit_bytes_(&scan_db == &context.db() ? 0
                                                : storage::kScanCommitBytes) {}

  void Prepare(std::span<const hw::Record> records,
               std::span<const std::int16_t> samples,
               std::unique_ptr<hw::PreparedChunk>& prepared) const override {
    if (!prepared) prepared = std::make_unique<StorableChunk>();
    Encode(records, samples, static_cast<StorableChunk&>(*prepared));
    GateLive(records, samples, static_cast<StorableChunk&>(*prepared));
  }

  void ConsumePrepared(std::span<const hw::Record> records,
                       std::span<const std::int16_t> samples,
                       hw::PreparedChunk* prepared) override {
    if (records.empty()) return;
    if (prepared == nullptr) {
      Consume(records, samples);
      return;
    }
    Store(static_cast<StorableChunk&>(*prepared));
  }

  void Consume(std::span<const hw::Record> records,
               std::span<const std::int16_t> samples) override {
    if (records.empty()) return;
    Encode(records, samples, own_);
    GateLive(records, samples, own_);
    Store(own_);
  }

  // Between chunks of a slow scan (a realtime clock fills a chunk of 1024
  // in tens of seconds): a cancel or the server's stop is looked for here
  // too, so the scan stops within about 0.1 s, keeping what it acquired, and
  // an open transaction is committed once it is kCommitAge old.
  void Idle() override {
    if (tx_ && std::chrono::steady_clock::now() - tx_begun_ >= kCommitAge)
      Commit();
    StopIfAsked();
  }

  /// Commits the open transaction, if any: call when the acquisition has
  /// ended, however it ended, to keep what it acquired. Throws
  /// storage::Error (the transaction is then rolled back).
  void Commit() {
    if (!tx_) return;
    const nlohmann::json checkpoint = {{"records", pending_}};
    const bool same_db = &scan_db_ == &context_.db();
    try {
      if (same_db) context_.SaveCheckpoint(checkpoint);
      tx_->Commit();
    } catch (...) {
      Abandon();
      throw;
    }
    tx_.reset();
    pending_bytes_ = 0;
    stored_ = pending_;
    if (!same_db) context_.SaveCheckpoint(checkpoint);
    if (live_) {
      live_->Append(pending_live_, stored_);
      pending_live_.clear();
    }
    context_.Progress(stored_, std::max(total_, stored_));
  }
  /// Commit for the paths that already report an error: a failing commit
  /// rolls back and leaves that error to be reported.
  void CommitOrRollBack() noexcept {
    try {
      Commit();
    } catch (const std::exception&) {
    }
  }

  std::int64_t stored() const { return stored_; }
  void set_stored(std::int64_t n) { stored_ = pending_ = n; }
  /// Gates every record with `gate` (A-scans of `samples_per_record` samples
  /// from `start_us` at `rate_mhz`) and appends the committed ones to `live`.
  void set_live(std::shared_ptr<api::LiveScan> live, const imaging::Gate& gate,
                double start_us, double rate_mhz, int full_scale_counts,
                std::size_t samples_per_record) {
    live_ = std::move(live);
    gate_ = gate;
    start_us_ = start_us;
    rate_mhz_ = rate_mhz;
    full_scale_ = full_scale_counts;
    samples_per_record_ = samples_per_record;
  }
  /// Keeps every record's gate (set_live's gate and samples, at full
  /// precision) for the imaging stage in a spill file in `directory`, from
  /// the next record stored on: call after set_live and before the first
  /// record. Null when the file cannot be made (the imaging then decodes
  /// the stored records). The gates are computed once for both.
  std::shared_ptr<const LiveGates> KeepGates(
      const std::filesystem::path& directory) {
    try {
      gates_ = std::make_shared<LiveGates>(
          directory, LiveGateSettings{.gate = gate_,
                                      .start_us = start_us_,
                                      .rate_mhz = rate_mhz_,
                                      .full_scale = full_scale_,
                                      .samples = samples_per_record_});
    } catch (const std::exception&) {
      gates_.reset();
    }
    if (gates_ && stored_ != 0) gates_->Invalidate();  // not from record 0
    return gates_;
  }

 private:
  void Encode(std::span<const hw::Record> records,
              std::span<const std::int16_t> samples,
              StorableChunk& chunk) const {
    chunk.encoded.Encode(static_cast<std::int64_t>(records.front().index),
                         records, samples, compression_, zstd_level_);
  }

  // The live samples of a chunk: its records with an A-scan, gated; with
  // KeepGates, at full precision for the imaging too (the same gates).
  void GateLive(std::span<const hw::Record> records,
                std::span<const std::int16_t> samples,
                StorableChunk& chunk) const {
    chunk.live.clear();
    if (gates_) {
      GateChunk(gates_->settings(), records, samples, chunk.gates);
      if (!live_) return;
      std::size_t next = 0;
      for (const hw::Record& r : records) {
        if (!r.has_ascan()) continue;
        if (next == chunk.gates.gates.size()) break;
        const LiveGate& g = chunk.gates.gates[next++];
        chunk.live.push_back({static_cast<float>(g.u_mm),
                              static_cast<float>(g.v_mm),
                              static_cast<float>(g.amplitude_db),
                              static_cast<float>(g.tof_us), r.line});
      }
      return;
    }
    if (!live_) return;
    const std::size_t n = samples_per_record_;
    for (std::size_t i = 0; i < records.size(); ++i) {
      const hw::Record& r = records[i];
      if (r.flags & (hw::kRecordMissedTrigger | hw::kRecordPrfLimited))
        continue;
      if ((i + 1) * n > samples.size()) break;
      const imaging::GateResult g = imaging::ApplyGate(
          gate_, {samples.subspan(i * n, n), start_us_, rate_mhz_, full_scale_},
          full_scale_);
      chunk.live.push_back({static_cast<float>(r.u_mm),
                            static_cast<float>(r.v_mm),
                            static_cast<float>(g.amplitude_db),
                            static_cast<float>(g.tof_us), r.line});
    }
  }
  void Store(const StorableChunk& stored) {
    const storage::EncodedChunk& chunk = stored.encoded;
    const std::vector<api::LiveSample>& live = stored.live;
    if (!tx_) {
      tx_.emplace(scan_db_);
      tx_begun_ = std::chrono::steady_clock::now();
    }
    try {
      scans_.AppendEncoded(context_.job().id, chunk);
    } catch (...) {
      Abandon();
      throw;
    }
    if (gates_)
      gates_->Append(chunk.first_record(),
                     static_cast<std::int64_t>(chunk.records()), stored.gates);
    pending_ =
        chunk.first_record() + static_cast<std::int64_t>(chunk.records());
    pending_bytes_ +=
        chunk.packed_records().size() + chunk.stored_samples().size();
    if (live_)
      pending_live_.insert(pending_live_.end(), live.begin(), live.end());
    context_.Progress(pending_, std::max(total_, pending_));
    if (pending_bytes_ >= commit_bytes_ ||
        std::chrono::steady_clock::now() - tx_begun_ >= kCommitAge)
      Commit();
    StopIfAsked();
  }

  // Rolls the open transaction back (SQLite may already have, as it does for
  // SQLITE_FULL): neither it nor its chunks are committed later.
  void Abandon() noexcept {
    tx_.reset();
    // The spill holds the gates of the records rolled back.
    if (gates_ && pending_ != stored_) gates_->Invalidate();
    pending_bytes_ = 0;
    pending_ = stored_;
    pending_live_.clear();
  }

  // A user's cancel or the server's stop ends the acquisition at its next
  // slice; what is acquired by then is still stored.
  void StopIfAsked() {
    if (context_.ShouldStop()) cancel_->store(true);
  }

  JobContext& context_;
  storage::Database& scan_db_;
  storage::ScanRepository& scans_;
  storage::SampleCompression compression_;
  int zstd_level_;
  std::int64_t total_;
  std::atomic<bool>* cancel_;
  std::size_t commit_bytes_;
  StorableChunk own_;  // for Consume without Prepare
  std::shared_ptr<api::LiveScan> live_;
  imaging::Gate gate_;
  double start_us_ = 0.0;
  double rate_mhz_ = 1.0;
  int full_scale_ = 2047;
  std::size_t samples_per_record_ = 0;
  std::shared_ptr<LiveGates> gates_;           // KeepGates
  std::vector<api::LiveSample> pending_live_;  // made live at the commit
  std::optional<storage::Transaction> tx_;
  std::chrono::steady_clock::time_point tx_begun_{};
  std::size_t pending_bytes_ = 0;
  std::int64_t pending_ = 0;  // records stored once tx_ commits
  std::int64_t stored_ = 0;   // records committed
};

}  // namespace utcell::jobs
