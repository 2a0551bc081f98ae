#include "storage/scan_repository.h"

#include <zstd.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <stdexcept>

#include "storage/sample_codec.h"

namespace utcell::storage {

static_assert(std::endian::native == std::endian::little,
              "the stored layouts are little-endian; add byte swapping to "
              "run on a big-endian host");

std::string_view ToString(SampleCompression compression) {
  switch (compression) {
    case SampleCompression::kZstd:
      return "zstd";
    case SampleCompression::kBitpack:
      return "bitpack";
    case SampleCompression::kNone:
      break;
  }
  return "none";
}

SampleCompression ParseSampleCompression(std::string_view text) {
  if (text == "none") return SampleCompression::kNone;
  if (text == "zstd") return SampleCompression::kZstd;
  if (text == "bitpack") return SampleCompression::kBitpack;
  throw std::invalid_argument("unknown sample compression '" +
                              std::string(text) + "' (none | zstd | bitpack)");
}

namespace {

template <typename T>
std::byte* Put(std::byte* out, const T& value) {
  std::memcpy(out, &value, sizeof(T));
  return out + sizeof(T);
}

template <typename T>
const std::byte* Take(const std::byte* in, T* value) {
  std::memcpy(value, in, sizeof(T));
  return in + sizeof(T);
}

template <typename T, std::size_t N>
std::byte* PutArray(std::byte* out, const std::array<T, N>& a) {
  std::memcpy(out, a.data(), sizeof(T) * N);
  return out + sizeof(T) * N;
}

template <typename T, std::size_t N>
const std::byte* TakeArray(const std::byte* in, std::array<T, N>* a) {
  std::memcpy(a->data(), in, sizeof(T) * N);
  return in + sizeof(T) * N;
}

}  // namespace

void PackScanRecord(const ScanRecord& r, std::byte* out) {
  std::byte* p = out;
  p = Put(p, r.time_s);
  p = Put(p, r.line);
  p = Put(p, r.flags);
  p = Put(p, r.u_mm);
  p = Put(p, r.v_mm);
  p = Put(p, r.positioner_rad);
  p = PutArray(p, r.p_W_TM);
  p = PutArray(p, r.q_W_TM);
  p = PutArray(p, r.p_W_TS);
  p = PutArray(p, r.q_W_TS);
  p = PutArray(p, r.joints_master_rad);
  p = PutArray(p, r.joints_slave_rad);
  p = Put(p, r.merged_increments);
  p = Put(p, r.saturated_samples);
  p = Put(p, r.min_count);
  p = Put(p, r.max_count);
  (void)p;
}

ScanRecord UnpackScanRecord(const std::byte* in) {
  ScanRecord r;
  const std::byte* p = in;
  p = Take(p, &r.time_s);
  p = Take(p, &r.line);
  p = Take(p, &r.flags);
  p = Take(p, &r.u_mm);
  p = Take(p, &r.v_mm);
  p = Take(p, &r.positioner_rad);
  p = TakeArray(p, &r.p_W_TM);
  p = TakeArray(p, &r.q_W_TM);
  p = TakeArray(p, &r.p_W_TS);
  p = TakeArray(p, &r.q_W_TS);
  p = TakeArray(p, &r.joints_master_rad);
  p = TakeArray(p, &r.joints_slave_rad);
  p = Take(p, &r.merged_increments);
  p = Take(p, &r.saturated_samples);
  p = Take(p, &r.min_count);
  p = Take(p, &r.max_count);
  (void)p;
  return r;
}

namespace {
// The packed size is the sum of the fields above.
constexpr std::size_t kPackedSum = 8 + 4 + 4 + 8 + 8 + 8 + 3 * 8 + 4 * 8 +
                                   3 * 8 + 4 * 8 + 6 * 8 + 6 * 8 + 4 + 4 + 2 +
                                   2;
static_assert(kPackedSum == kScanRecordBytes);
}  // namespace

/// The chunk being written and the zstd decompression context, reused
/// across chunks (allocated once per repository).
struct ScanRepository::Codec {
  EncodedChunk chunk;
  ZSTD_DCtx* dctx = nullptr;
  ~Codec() { ZSTD_freeDCtx(dctx); }
};

EncodedChunk::EncodedChunk() = default;

EncodedChunk::~EncodedChunk() { ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(cctx_)); }

template <class RecordAt>
void EncodedChunk::EncodeRecords(std::int64_t first_record, std::size_t n,
                                 const RecordAt& record,
                                 std::span<const std::int16_t> samples,
                                 SampleCompression compression,
                                 int zstd_level) {
  if (n == 0) throw std::invalid_argument("a chunk needs records");
  if (samples.size() % n != 0)
    throw std::invalid_argument("a chunk of " + std::to_string(n) +
                                " records has " +
                                std::to_string(samples.size()) +
                                " samples: not a whole number per record");
  double u_min = std::numeric_limits<double>::infinity(), u_max = -u_min;
  double v_min = u_min, v_max = -u_min;
  packed_.resize(n * kScanRecordBytes);
  for (std::size_t i = 0; i < n; ++i) {
    const ScanRecord& r = record(i);  // a temporary lives as long
    if (!std::isfinite(r.u_mm) || !std::isfinite(r.v_mm))
      throw std::invalid_argument("record " + std::to_string(first_record + i) +
                                  " has a non-finite (u, v)");
    u_min = std::min(u_min, r.u_mm);
    u_max = std::max(u_max, r.u_mm);
    v_min = std::min(v_min, r.v_mm);
    v_max = std::max(v_max, r.v_mm);
    PackScanRecord(r, packed_.data() + i * kScanRecordBytes);
  }
  const auto raw = std::as_bytes(samples);
  stored_ = raw;
  if (compression == SampleCompression::kZstd) {
    if (!cctx_) cctx_ = ZSTD_createCCtx();
    if (!cctx_) throw std::bad_alloc();
    compressed_.resize(ZSTD_compressBound(raw.size()));
    const std::size_t size = ZSTD_compressCCtx(
        static_cast<ZSTD_CCtx*>(cctx_), compressed_.data(), compressed_.size(),
        raw.data(), raw.size(), zstd_level);
    if (ZSTD_isError(size))
      throw std::runtime_error(std::string("zstd compression failed: ") +
                               ZSTD_getErrorName(size));
    stored_ = std::span(compressed_.data(), size);
  } else if (compression == SampleCompression::kBitpack) {
    compressed_.resize(BitpackBound(samples.size()));
    const std::size_t size = BitpackEncode(samples, compressed_);
    stored_ = std::span(compressed_.data(), size);
  }
  first_record_ = first_record;
  records_ = n;
  raw_values_ = samples.size();
  compression_ = compression;
  u_min_ = u_min;
  u_max_ = u_max;
  v_min_ = v_min;
  v_max_ = v_max;
}

void EncodedChunk::Encode(std::int64_t first_record,
                          std::span<const ScanRecord> records,
                          std::span<const std::int16_t> samples,
                          SampleCompression compression, int zstd_level) {
  EncodeRecords(
      first_record, records.size(),
      [&](std::size_t i) -> const ScanRecord& { return records[i]; }, samples,
      compression, zstd_level);
}

void EncodedChunk::Encode(std::int64_t first_record,
                          std::span<const hw::Record> records,
                          std::span<const std::int16_t> samples,
                          SampleCompression compression, int zstd_level) {
  EncodeRecords(
      first_record, records.size(),
      [&](std::size_t i) { return ScanRecordOf(records[i]); }, samples,
      compression, zstd_level);
}

ScanRecord ScanRecordOf(const hw::Record& r) {
  ScanRecord s;
  s.time_s = r.time_s;
  s.line = r.line;
  s.flags = r.flags;
  s.u_mm = r.u_mm;
  s.v_mm = r.v_mm;
  s.positioner_rad = r.positioner_rad;
  const auto pose = [](const Eigen::Isometry3d& X, std::array<double, 3>* p,
                       std::array<double, 4>* q) {
    const Eigen::Quaterniond quat(X.rotation());
    *p = {X.translation().x(), X.translation().y(), X.translation().z()};
    *q = {quat.w(), quat.x(), quat.y(), quat.z()};
  };
  pose(r.X_WTM, &s.p_W_TM, &s.q_W_TM);
  pose(r.X_WTS, &s.p_W_TS, &s.q_W_TS);
  for (int j = 0; j < 6; ++j) {
    s.joints_master_rad[j] = r.q_master[j];
    s.joints_slave_rad[j] = r.q_slave[j];
  }
  s.merged_increments = r.merged_increments;
  s.saturated_samples = r.saturated_samples;
  s.min_count = r.min_count;
  s.max_count = r.max_count;
  return s;
}

ScanRepository::ScanRepository(Database& db, Clock clock)
    : db_(db), clock_(std::move(clock)), codec_(std::make_unique<Codec>()) {}

ScanRepository::~ScanRepository() = default;

void ScanRepository::Create(std::string_view job_id,
                            std::string_view settings_json,
                            int samples_per_record,
                            std::int64_t records_expected,
                            SampleCompression compression, int zstd_level) {
  if (samples_per_record < 1)
    throw std::invalid_argument("samples_per_record must be >= 1");
  if (records_expected < 0)
    throw std::invalid_argument("records_expected must be >= 0");
  if (zstd_level < ZSTD_minCLevel() || zstd_level > ZSTD_maxCLevel())
    throw std::invalid_argument("zstd level out of range");
  auto s = db_.Cached(
      "INSERT INTO scans (job_id, settings_json, samples_per_record, "
      "record_layout, compression, zstd_level, records_expected, created_at) "
      "VALUES (:job, :settings, :spr, :layout, :compression, :level, "
      ":expected, :now)");
  s->BindText(":job", job_id);
  s->BindText(":settings", settings_json);
  s->BindInt64(":spr", samples_per_record);
  s->BindInt64(":layout", kScanRecordLayout);
  s->BindText(":compression", ToString(compression));
  s->BindInt64(":level", zstd_level);
  s->BindInt64(":expected", records_expected);
  s->BindText(":now", FormatTimestamp(clock_()));
  s->Run();
}

std::optional<ScanInfo> ScanRepository::Info(std::string_view job_id) {
  auto s = db_.Cached(
      "SELECT settings_json, samples_per_record, compression, "
      "records_expected, records_stored, chunks, sample_bytes_stored, "
      "sample_bytes_raw, created_at, zstd_level FROM scans WHERE job_id = "
      ":job");
  s->BindText(":job", job_id);
  if (!s->Step()) return std::nullopt;
  ScanInfo info;
  info.job_id = std::string(job_id);
  info.settings_json = s->ColumnText(0);
  info.samples_per_record = static_cast<int>(s->ColumnInt64(1));
  info.compression = ParseSampleCompression(s->ColumnTextView(2));
  info.records_expected = s->ColumnInt64(3);
  info.records_stored = s->ColumnInt64(4);
  info.chunks = s->ColumnInt64(5);
  info.sample_bytes_stored = s->ColumnInt64(6);
  info.sample_bytes_raw = s->ColumnInt64(7);
  info.created_at = s->ColumnText(8);
  info.zstd_level = static_cast<int>(s->ColumnInt64(9));
  return info;
}

void ScanRepository::AppendChunk(std::string_view job_id,
                                 std::int64_t first_record,
                                 std::span<const ScanRecord> records,
                                 std::span<const std::int16_t> samples) {
  // The scan's codec; AppendEncoded checks the rest.
  SampleCompression compression = SampleCompression::kNone;
  int level = kDefaultZstdLevel;
  {
    auto s = db_.Cached(
        "SELECT compression, zstd_level FROM scans WHERE job_id = :job");
    s->BindText(":job", job_id);
    if (!s->Step())
      throw Error(ErrorKind::kConstraint, 19 /* SQLITE_CONSTRAINT */,
                  "job " + std::string(job_id) + " has no scan");
    compression = ParseSampleCompression(s->ColumnTextView(0));
    level = static_cast<int>(s->ColumnInt64(1));
  }
  codec_->chunk.Encode(first_record, records, samples, compression, level);
  AppendEncoded(job_id, codec_->chunk);
}

void ScanRepository::AppendEncoded(std::string_view job_id,
                                   const EncodedChunk& chunk) {
  int samples_per_record = 0;
  std::int64_t stored = 0;
  SampleCompression compression = SampleCompression::kNone;
  {
    auto s = db_.Cached(
        "SELECT samples_per_record, records_stored, compression "
        "FROM scans WHERE job_id = :job");
    s->BindText(":job", job_id);
    if (!s->Step())
      throw Error(ErrorKind::kConstraint, 19 /* SQLITE_CONSTRAINT */,
                  "job " + std::string(job_id) + " has no scan");
    samples_per_record = static_cast<int>(s->ColumnInt64(0));
    stored = s->ColumnInt64(1);
    compression = ParseSampleCompression(s->ColumnTextView(2));
  }
  const std::size_t n = chunk.records();
  if (n == 0) throw std::invalid_argument("a chunk needs records");
  if (chunk.first_record() != stored)
    throw std::invalid_argument(
        "chunk starts at record " + std::to_string(chunk.first_record()) +
        " but the scan holds " + std::to_string(stored) +
        " records: chunks must be contiguous");
  if (chunk.raw_sample_values() !=
      n * static_cast<std::size_t>(samples_per_record))
    throw std::invalid_argument(
        "a chunk of " + std::to_string(n) + " records needs " +
        std::to_string(n * samples_per_record) + " samples, got " +
        std::to_string(chunk.raw_sample_values()));
  if (chunk.compression() != compression)
    throw std::invalid_argument("the chunk is encoded with " +
                                std::string(ToString(chunk.compression())) +
                                " but the scan stores " +
                                std::string(ToString(compression)));
  const auto raw_bytes = static_cast<std::int64_t>(chunk.raw_sample_values() *
                                                   sizeof(std::int16_t));
  const std::span<const std::byte> stored_samples = chunk.stored_samples();

  Transaction tx(db_);
  {
    auto s = db_.Cached(
        "INSERT INTO scan_chunks (job_id, first_record, record_count, u_min, "
        "u_max, v_min, v_max, records) VALUES (:job, :first, :count, :u0, "
        ":u1, :v0, :v1, :records)");
    s->BindText(":job", job_id);
    s->BindInt64(":first", chunk.first_record());
    s->BindInt64(":count", static_cast<std::int64_t>(n));
    s->BindDouble(":u0", chunk.u_min());
    s->BindDouble(":u1", chunk.u_max());
    s->BindDouble(":v0", chunk.v_min());
    s->BindDouble(":v1", chunk.v_max());
    s->BindBlobNoCopy(":records", chunk.packed_records());
    s->Run();
  }
  const std::int64_t chunk_id = db_.LastInsertRowid();
  {
    auto s = db_.Cached(
        "INSERT INTO scan_samples (chunk_id, raw_bytes, data) VALUES (:id, "
        ":raw, :data)");
    s->BindInt64(":id", chunk_id);
    s->BindInt64(":raw", raw_bytes);
    s->BindBlobNoCopy(":data", stored_samples);
    s->Run();
  }
  {
    auto s = db_.Cached(
        "UPDATE scans SET records_stored = records_stored + :n, chunks = "
        "chunks + 1, sample_bytes_stored = sample_bytes_stored + :bytes, "
        "sample_bytes_raw = sample_bytes_raw + :raw WHERE job_id = :job");
    s->BindInt64(":n", static_cast<std::int64_t>(n));
    s->BindInt64(":bytes", static_cast<std::int64_t>(stored_samples.size()));
    s->BindInt64(":raw", raw_bytes);
    s->BindText(":job", job_id);
    s->Run();
  }
  tx.Commit();
}

namespace {

// The samples of a chunk as stored (`data`, `raw_bytes` once decoded) into
// `out` (expected_values of them). Throws Error kOther/SQLITE_CORRUPT when
// they do not decode to that.
void DecodeSamples(SampleCompression compression,
                   std::span<const std::byte> data, std::size_t raw_bytes,
                   std::size_t expected_values, ZSTD_DCtx** dctx,
                   std::vector<std::int16_t>& out) {
  if (raw_bytes != expected_values * sizeof(std::int16_t))
    throw Error(ErrorKind::kOther, 11 /* SQLITE_CORRUPT */,
                "scan chunk holds " + std::to_string(raw_bytes) +
                    " sample bytes, its records need " +
                    std::to_string(expected_values * sizeof(std::int16_t)));
  out.resize(expected_values);
  if (compression == SampleCompression::kNone) {
    if (data.size() != raw_bytes)
      throw Error(ErrorKind::kOther, 11, "scan chunk sample size mismatch");
    std::memcpy(out.data(), data.data(), raw_bytes);
    return;
  }
  if (compression == SampleCompression::kBitpack) {
    try {
      BitpackDecode(data, out);
    } catch (const std::runtime_error& e) {
      throw Error(ErrorKind::kOther, 11,
                  std::string("scan chunk does not decode: ") + e.what());
    }
    return;
  }
  if (*dctx == nullptr) *dctx = ZSTD_createDCtx();
  if (*dctx == nullptr) throw std::bad_alloc();
  const std::size_t size = ZSTD_decompressDCtx(*dctx, out.data(), raw_bytes,
                                               data.data(), data.size());
  if (ZSTD_isError(size) || size != raw_bytes)
    throw Error(
        ErrorKind::kOther, 11,
        std::string("scan chunk does not decompress: ") +
            (ZSTD_isError(size) ? ZSTD_getErrorName(size) : "wrong size"));
}

}  // namespace

std::vector<std::int16_t> ScanRepository::ReadSamples(
    std::int64_t chunk_id, SampleCompression compression,
    std::size_t expected_values) {
  auto s = db_.Cached(
      "SELECT raw_bytes, data FROM scan_samples WHERE chunk_id = :id");
  s->BindInt64(":id", chunk_id);
  if (!s->Step())
    throw Error(ErrorKind::kOther, 1, "scan chunk without samples");
  const auto raw_bytes = static_cast<std::size_t>(s->ColumnInt64(0));
  std::vector<std::int16_t> out;
  DecodeSamples(compression, s->ColumnBlobView(1), raw_bytes, expected_values,
                &codec_->dctx, out);
  return out;
}

namespace {
// DecodeSamples of bit-packed samples in a window of each record of `period`
// samples alone (BitpackDecodeWindow); the same errors.
void DecodeSampleWindow(std::span<const std::byte> data, std::size_t raw_bytes,
                        std::size_t expected_values, std::size_t period,
                        const SampleWindow& window,
                        std::vector<std::int16_t>& out) {
  if (raw_bytes != expected_values * sizeof(std::int16_t))
    throw Error(ErrorKind::kOther, 11 /* SQLITE_CORRUPT */,
                "scan chunk holds " + std::to_string(raw_bytes) +
                    " sample bytes, its records need " +
                    std::to_string(expected_values * sizeof(std::int16_t)));
  out.resize(expected_values);
  try {
    BitpackDecodeWindow(data, out, period, window.first, window.count);
  } catch (const std::runtime_error& e) {
    throw Error(ErrorKind::kOther, 11,
                std::string("scan chunk does not decode: ") + e.what());
  }
}

struct ScanShape {
  int samples_per_record = 0;
  SampleCompression compression = SampleCompression::kNone;
};

std::optional<ScanShape> Shape(Database& db, std::string_view job_id) {
  auto s = db.Cached(
      "SELECT samples_per_record, compression FROM scans WHERE job_id = :job");
  s->BindText(":job", job_id);
  if (!s->Step()) return std::nullopt;
  return ScanShape{static_cast<int>(s->ColumnInt64(0)),
                   ParseSampleCompression(s->ColumnTextView(1))};
}
}  // namespace

std::optional<StoredAscan> ScanRepository::Get(std::string_view job_id,
                                               std::int64_t index) {
  if (index < 0) return std::nullopt;
  auto shape = Shape(db_, job_id);
  if (!shape) return std::nullopt;
  std::int64_t chunk_id = 0, first = 0, count = 0;
  StoredAscan out;
  {
    auto s = db_.Cached(
        "SELECT id, first_record, record_count, records FROM scan_chunks "
        "WHERE job_id = :job AND first_record <= :index "
        "ORDER BY first_record DESC LIMIT 1");
    s->BindText(":job", job_id);
    s->BindInt64(":index", index);
    if (!s->Step()) return std::nullopt;
    chunk_id = s->ColumnInt64(0);
    first = s->ColumnInt64(1);
    count = s->ColumnInt64(2);
    if (index >= first + count) return std::nullopt;
    const auto records = s->ColumnBlobView(3);
    const auto offset = static_cast<std::size_t>(index - first);
    if (records.size() != static_cast<std::size_t>(count) * kScanRecordBytes)
      throw Error(ErrorKind::kOther, 11, "scan chunk record size mismatch");
    out.record = UnpackScanRecord(records.data() + offset * kScanRecordBytes);
  }
  const auto spr = static_cast<std::size_t>(shape->samples_per_record);
  std::vector<std::int16_t> all = ReadSamples(
      chunk_id, shape->compression, static_cast<std::size_t>(count) * spr);
  const auto offset = static_cast<std::size_t>(index - first) * spr;
  out.samples.assign(all.begin() + offset, all.begin() + offset + spr);
  out.index = index;
  return out;
}

std::optional<StoredAscan> ScanRepository::Nearest(std::string_view job_id,
                                                   double u_mm, double v_mm) {
  if (!std::isfinite(u_mm) || !std::isfinite(v_mm))
    throw std::invalid_argument("u_mm and v_mm must be finite");
  // Chunks by the squared distance from (u, v) to their bounding box: a chunk
  // whose box is farther than the best record so far cannot hold a nearer one.
  auto s = db_.Cached(
      "SELECT first_record, record_count, records, "
      "MAX(u_min - :u, :u - u_max, 0.0) * MAX(u_min - :u, :u - u_max, 0.0) + "
      "MAX(v_min - :v, :v - v_max, 0.0) * MAX(v_min - :v, :v - v_max, 0.0) "
      "AS d2 FROM scan_chunks WHERE job_id = :job ORDER BY d2, first_record");
  s->BindText(":job", job_id);
  s->BindDouble(":u", u_mm);
  s->BindDouble(":v", v_mm);
  double best_d2 = std::numeric_limits<double>::infinity();
  std::int64_t best = -1;
  while (s->Step()) {
    if (s->ColumnDouble(3) > best_d2) break;
    const std::int64_t first = s->ColumnInt64(0);
    const std::int64_t count = s->ColumnInt64(1);
    const auto records = s->ColumnBlobView(2);
    if (records.size() != static_cast<std::size_t>(count) * kScanRecordBytes)
      throw Error(ErrorKind::kOther, 11, "scan chunk record size mismatch");
    for (std::int64_t i = 0; i < count; ++i) {
      // u and v sit at bytes 16 and 24 of the packed layout.
      double u = 0, v = 0;
      const std::byte* p = records.data() + i * kScanRecordBytes;
      std::memcpy(&u, p + 16, sizeof u);
      std::memcpy(&v, p + 24, sizeof v);
      const double d2 = (u - u_mm) * (u - u_mm) + (v - v_mm) * (v - v_mm);
      if (d2 < best_d2 || (d2 == best_d2 && first + i < best)) {
        best_d2 = d2;
        best = first + i;
      }
    }
  }
  s->Reset();
  if (best < 0) return std::nullopt;
  return Get(job_id, best);
}

std::int64_t ScanRepository::ForEachChunk(
    std::string_view job_id,
    const std::function<void(const ScanChunkView&)>& visit,
    ScanChunkRange range, SampleWindow window) {
  return VisitChunks(job_id, visit, range, /*with_samples=*/true, window);
}

std::int64_t ScanRepository::ForEachChunkRecords(
    std::string_view job_id,
    const std::function<void(const ScanChunkView&)>& visit,
    ScanChunkRange range) {
  return VisitChunks(job_id, visit, range, /*with_samples=*/false);
}

std::int64_t ScanRepository::VisitChunks(
    std::string_view job_id,
    const std::function<void(const ScanChunkView&)>& visit,
    ScanChunkRange range, bool with_samples, SampleWindow window) {
  auto shape = Shape(db_, job_id);
  if (!shape) return 0;
  const auto spr = static_cast<std::size_t>(shape->samples_per_record);
  // A window short of the whole record, cut to it: bit-packed samples are
  // decoded there alone.
  window.first = std::min(window.first, spr);
  window.count = std::min(window.count, spr - window.first);
  const bool windowed =
      shape->compression == SampleCompression::kBitpack && window.count < spr;
  // Chunk ids in record order first, so that reading one chunk's blobs does
  // not interleave with an open cursor on the same table.
  std::vector<std::pair<std::int64_t, std::int64_t>> chunks;  // id, first
  {
    auto s = db_.Cached(
        "SELECT id, first_record FROM scan_chunks WHERE job_id = :job AND "
        "first_record >= :first AND first_record < :end ORDER BY "
        "first_record");
    s->BindText(":job", job_id);
    s->BindInt64(":first", range.first_record);
    s->BindInt64(":end", range.end_record);
    while (s->Step()) chunks.emplace_back(s->ColumnInt64(0), s->ColumnInt64(1));
  }
  // Decoded straight from the row's blobs into buffers kept for the next
  // chunk.
  std::vector<ScanRecord> records;
  std::vector<std::int16_t> samples;
  std::int64_t visited = 0;
  for (const auto& [id, first] : chunks) {
    {
      auto s = with_samples
                   ? db_.Cached(
                         "SELECT c.record_count, c.records, s.raw_bytes, "
                         "s.data FROM scan_chunks c LEFT JOIN scan_samples s "
                         "ON s.chunk_id = c.id WHERE c.id = :id")
                   : db_.Cached(
                         "SELECT record_count, records FROM scan_chunks WHERE "
                         "id = :id");
      s->BindInt64(":id", id);
      if (!s->Step()) continue;  // deleted meanwhile
      if (with_samples && s->ColumnIsNull(3))
        throw Error(ErrorKind::kOther, 1, "scan chunk without samples");
      const auto count = static_cast<std::size_t>(s->ColumnInt64(0));
      const auto packed = s->ColumnBlobView(1);
      if (packed.size() != count * kScanRecordBytes)
        throw Error(ErrorKind::kOther, 11, "scan chunk record size mismatch");
      records.resize(count);
      for (std::size_t i = 0; i < count; ++i)
        records[i] = UnpackScanRecord(packed.data() + i * kScanRecordBytes);
      if (with_samples && windowed) {
        DecodeSampleWindow(s->ColumnBlobView(3),
                           static_cast<std::size_t>(s->ColumnInt64(2)),
                           count * spr, spr, window, samples);
      } else if (with_samples) {
        DecodeSamples(shape->compression, s->ColumnBlobView(3),
                      static_cast<std::size_t>(s->ColumnInt64(2)), count * spr,
                      &codec_->dctx, samples);
      }
    }
    visit(ScanChunkView{first, records, samples});
    visited += static_cast<std::int64_t>(records.size());
  }
  return visited;
}

}  // namespace utcell::storage
