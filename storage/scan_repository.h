#pragma once

// Position-tagged A-scans of a scan job (DESIGN.md "Storage").
//
// One `scans` row per job holds what is needed to interpret an A-scan alone
// (the acquisition settings as JSON, the samples per record) and the count of
// records stored. Records arrive in chunks; each chunk is one `scan_chunks`
// row (the records' metadata packed in a fixed little-endian layout, and the
// chunk's (u, v) bounding box for nearest-position queries) and one
// `scan_samples` row (the int16 samples of all its records, optionally zstd
// compressed). A chunk must start exactly where the stored records end, so a
// record can be neither lost nor stored twice; the caller writes a chunk and
// the job's checkpoint in one transaction. Deleting the job cascades to all of
// it.

#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "hw/acquisition.h"
#include "storage/clock.h"
#include "storage/database.h"

namespace utcell::storage {

/// How the samples of a chunk are stored.
enum class SampleCompression {
  kNone,  ///< int16 little-endian, records back to back
  kZstd,  ///< the same bytes, zstd-compressed (one frame per chunk)
  /// Bit-packed blocks of 32 samples (storage/sample_codec.h): as small as
  /// zstd level 1 on A-scans, several times faster.
  kBitpack,
};
std::string_view ToString(SampleCompression compression);
/// "none" | "zstd" | "bitpack"; throws std::invalid_argument otherwise.
SampleCompression ParseSampleCompression(std::string_view text);

/// One record's metadata as stored (frames as in hw/acquisition.h: W the
/// workpiece; TM / TS the master / slave probe tools; poses from the encoders).
/// Quaternions are (w, x, y, z), unit.
struct ScanRecord {
  double time_s = 0.0;
  std::int32_t line = -1;
  std::uint32_t flags = 0;  ///< hw::RecordFlag bits
  double u_mm = 0.0;
  double v_mm = 0.0;
  double positioner_rad = 0.0;
  std::array<double, 3> p_W_TM{};
  std::array<double, 4> q_W_TM{1, 0, 0, 0};
  std::array<double, 3> p_W_TS{};
  std::array<double, 4> q_W_TS{1, 0, 0, 0};
  std::array<double, 6> joints_master_rad{};
  std::array<double, 6> joints_slave_rad{};
  std::int32_t merged_increments = 0;
  std::int32_t saturated_samples = 0;
  std::int16_t min_count = 0;
  std::int16_t max_count = 0;
};

/// Bytes of one packed ScanRecord.
inline constexpr std::size_t kScanRecordBytes = 260;
/// Version of the packed layout (stored per scan).
inline constexpr int kScanRecordLayout = 1;

/// The stored form of a record the acquisition emitted (hw::Record): the
/// probes' poses as position and unit quaternion, the joints, flags and
/// statistics. Never throws.
ScanRecord ScanRecordOf(const hw::Record& record);

/// Packs / unpacks the fixed layout (little-endian, no padding).
void PackScanRecord(const ScanRecord& record, std::byte* out);
ScanRecord UnpackScanRecord(const std::byte* in);

struct ScanInfo {
  std::string job_id;
  std::string settings_json;  ///< acquisition settings (see the pipeline)
  int samples_per_record = 0;
  SampleCompression compression = SampleCompression::kNone;
  std::int64_t records_expected = 0;  ///< of the whole scan, as planned
  std::int64_t records_stored = 0;
  std::int64_t chunks = 0;
  std::int64_t sample_bytes_stored = 0;  ///< after compression
  std::int64_t sample_bytes_raw = 0;
  int zstd_level = 1;  ///< for kZstd
  std::string created_at;
};

/// One A-scan with its record.
struct StoredAscan {
  std::int64_t index = 0;
  ScanRecord record;
  std::vector<std::int16_t> samples;
};

/// A chunk as read back, for whole-scan passes (imaging).
struct ScanChunkView {
  std::int64_t first_record = 0;
  std::span<const ScanRecord> records;
  std::span<const std::int16_t> samples;  ///< records.size() × samples/record
};

/// A chunk of records packed and its samples encoded as AppendEncoded stores
/// them: the CPU part of appending, which needs no database and so can run
/// on another thread. Reusable: Encode keeps the buffers and the zstd
/// context for the next chunk. Not thread-safe (one per thread).
class EncodedChunk {
 public:
  EncodedChunk();
  ~EncodedChunk();
  EncodedChunk(const EncodedChunk&) = delete;
  EncodedChunk& operator=(const EncodedChunk&) = delete;

  /// Packs `records` (records first_record, first_record + 1, …) and encodes
  /// `samples` with `compression` (`zstd_level` for kZstd). Throws
  /// std::invalid_argument for no records, samples not a whole number per
  /// record, or a record with a non-finite (u, v) (named by its index).
  void Encode(std::int64_t first_record, std::span<const ScanRecord> records,
              std::span<const std::int16_t> samples,
              SampleCompression compression,
              int zstd_level = kDefaultZstdLevel);
  /// The same for the records as the acquisition emitted them, each stored
  /// as ScanRecordOf gives it.
  void Encode(std::int64_t first_record, std::span<const hw::Record> records,
              std::span<const std::int16_t> samples,
              SampleCompression compression,
              int zstd_level = kDefaultZstdLevel);

  std::int64_t first_record() const { return first_record_; }
  std::size_t records() const { return records_; }
  std::size_t raw_sample_values() const { return raw_values_; }
  SampleCompression compression() const { return compression_; }
  /// The packed records (kScanRecordBytes each) and the stored samples.
  std::span<const std::byte> packed_records() const { return packed_; }
  std::span<const std::byte> stored_samples() const { return stored_; }
  double u_min() const { return u_min_; }
  double u_max() const { return u_max_; }
  double v_min() const { return v_min_; }
  double v_max() const { return v_max_; }

  static constexpr int kDefaultZstdLevel = 1;

 private:
  // Packs n records, each the ScanRecord `record(i)` gives, and encodes the
  // samples: the body of both Encodes.
  template <class RecordAt>
  void EncodeRecords(std::int64_t first_record, std::size_t n,
                     const RecordAt& record,
                     std::span<const std::int16_t> samples,
                     SampleCompression compression, int zstd_level);

  std::int64_t first_record_ = 0;
  std::size_t records_ = 0;
  std::size_t raw_values_ = 0;
  SampleCompression compression_ = SampleCompression::kNone;
  double u_min_ = 0.0, u_max_ = 0.0, v_min_ = 0.0, v_max_ = 0.0;
  std::vector<std::byte> packed_;
  std::vector<std::byte> compressed_;
  std::span<const std::byte> stored_;  // compressed_, or the caller's samples
  void* cctx_ = nullptr;               // ZSTD_CCtx
};

/// The chunks whose first record lies in [first_record, end_record): ranges
/// that tile the records visit every chunk once (a pass split among threads,
/// each on its own connection).
struct ScanChunkRange {
  std::int64_t first_record = 0;
  std::int64_t end_record = std::numeric_limits<std::int64_t>::max();
};

/// The samples [first, first + count) of each record (ForEachChunk): the
/// others of a bit-packed scan are then not decoded (their values in the
/// chunk's view are unspecified). The default is every sample.
struct SampleWindow {
  std::size_t first = 0;
  std::size_t count = std::numeric_limits<std::size_t>::max();
};

/// Scans in one Database (same thread rules as Database). Methods throw Error
/// (SQLite) and std::invalid_argument for misuse (wrong sizes, a chunk out of
/// order).
class ScanRepository {
 public:
  explicit ScanRepository(Database& db, Clock clock = SystemClock());
  ~ScanRepository();
  ScanRepository(const ScanRepository&) = delete;
  ScanRepository& operator=(const ScanRepository&) = delete;

  /// Creates the scan of `job_id`. Throws Error kConstraint when the job does
  /// not exist or already has a scan; std::invalid_argument for
  /// samples_per_record < 1 or records_expected < 0.
  void Create(std::string_view job_id, std::string_view settings_json,
              int samples_per_record, std::int64_t records_expected,
              SampleCompression compression,
              int zstd_level = kDefaultZstdLevel);
  std::optional<ScanInfo> Info(std::string_view job_id);

  /// Appends records first_record … first_record + records.size() − 1 with
  /// their samples (records.size() × samples_per_record values). Throws
  /// std::invalid_argument unless first_record equals the records stored so
  /// far (no gap, no duplicate), records is not empty and the sample count
  /// matches; Error kConstraint when the scan does not exist. Call inside the
  /// caller's transaction together with the job's checkpoint.
  void AppendChunk(std::string_view job_id, std::int64_t first_record,
                   std::span<const ScanRecord> records,
                   std::span<const std::int16_t> samples);
  /// AppendChunk of a chunk encoded beforehand (EncodedChunk::Encode, e.g. on
  /// another thread). Throws as AppendChunk, and std::invalid_argument when
  /// the chunk's compression is not the scan's. With kNone the chunk refers
  /// to the caller's samples, which must still be alive.
  void AppendEncoded(std::string_view job_id, const EncodedChunk& chunk);

  /// The A-scan of record `index`, reading one chunk; nullopt when the job
  /// has no scan or no such record (yet).
  std::optional<StoredAscan> Get(std::string_view job_id, std::int64_t index);
  /// The record nearest to (u, v) in the surface's coordinates (Euclidean in
  /// mm; ties: the lower index). Reads the chunks in order of their bounding
  /// box's distance and stops when no nearer record can follow, so it touches
  /// a few chunks, not the scan. nullopt when no record is stored.
  std::optional<StoredAscan> Nearest(std::string_view job_id, double u_mm,
                                     double v_mm);
  /// Calls `visit` for every stored chunk of `range` in record order (one
  /// chunk in memory at a time), its samples decoded in `window` (a window
  /// past a record's end is cut to it). Returns the records visited.
  std::int64_t ForEachChunk(
      std::string_view job_id,
      const std::function<void(const ScanChunkView&)>& visit,
      ScanChunkRange range = {}, SampleWindow window = {});
  /// ForEachChunk without the samples: each chunk's records alone, its
  /// `samples` empty. Reads and decodes the records' bytes only (about a
  /// sixth of a bit-packed chunk, a tenth of a raw one).
  std::int64_t ForEachChunkRecords(
      std::string_view job_id,
      const std::function<void(const ScanChunkView&)>& visit,
      ScanChunkRange range = {});

  static constexpr int kDefaultZstdLevel = 1;

 private:
  struct Codec;
  std::vector<std::int16_t> ReadSamples(std::int64_t chunk_id,
                                        SampleCompression compression,
                                        std::size_t expected_values);
  std::int64_t VisitChunks(
      std::string_view job_id,
      const std::function<void(const ScanChunkView&)>& visit,
      ScanChunkRange range, bool with_samples, SampleWindow window = {});
  Database& db_;
  Clock clock_;
  std::unique_ptr<Codec> codec_;
};

}  // namespace utcell::storage
