// The storage path alone against the disk's floor. Reads a stored scan (for
// example the one tests/bench/scan_tube.sh -k leaves: the job's scan file),
// encodes its chunks in memory as the acquisition's workers do, then times
// what the scan's storing thread does with them (server/jobs/scan_pipeline.cc
// StoringSink) into a fresh database in DEST_DIR, in the same run as the
// same number of bytes written with write() and fdatasync into DEST_DIR
// (what `dd bs=1M conv=fdatasync` does), before and after the replay: the
// floor; and twice over, as WAL mode must (WAL, then checkpoint).
//
//   scan_store_replay SOURCE_DB DEST_DIR [--store file|main]
//                     [--commit-mib M] [--page-size BYTES]
//                     [--chunk-records N] [--restart-mib M]
//                     [--interval-ms T] [--job ID]
//
// --store file (the server's): the chunks go into the job's scan file
// (storage/scan_file.h: a rollback journal, 64 KiB pages) in transactions
// of --commit-mib MiB (default storage::kScanCommitBytes); after each, the
// job's checkpoint and (every 100 ms) progress in the main database, in WAL
// mode with the BackgroundCheckpointer. A committed transaction is synced.
// --store main (the server's before scan files, and an in-memory server's):
// one transaction per chunk in the main database with the job's checkpoint,
// progress every 100 ms, the BackgroundCheckpointer running; then a
// TRUNCATE checkpoint, after which every byte is in the database file and
// synced. --page-size (default: the server's, 0: SQLite's), --restart-mib
// and --interval-ms (the checkpointer's bound on the WAL and its period,
// default the scan pipeline's, 64 MiB and 50 ms) apply to it.
// --chunk-records: regroup the records into chunks of N (default: as stored).
//
// No emulation runs, so the ratio is SQLite's and the disk's alone, not the
// CPU the emulated hardware takes from the same two cores.

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "storage/checkpointer.h"
#include "storage/database.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/scan_file.h"
#include "storage/scan_repository.h"

namespace utcell::storage {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) +
         1e-9 * static_cast<double>(ts.tv_nsec);
}

[[noreturn]] void Fail(const std::string& message) {
  std::fprintf(stderr, "scan_store_replay: %s\n", message.c_str());
  std::exit(1);
}

constexpr std::int64_t kBlockBytes = std::int64_t{1} << 20;  // dd bs=1M

int Create(const std::filesystem::path& path) {
  const int fd = open(path.c_str(), O_RDWR | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) Fail("cannot create " + path.string() + ": " + strerror(errno));
  return fd;
}

void Put(int fd, const char* data, std::size_t n) {
  if (write(fd, data, n) != static_cast<ssize_t>(n))
    Fail("write: " + std::string(strerror(errno)));
}

void Sync(int fd) {
  if (fdatasync(fd) != 0) Fail("fdatasync: " + std::string(strerror(errno)));
}

// `bytes` zero bytes into `fd` in 1 MiB writes.
void PutZeros(int fd, std::int64_t bytes) {
  const std::vector<char> block(static_cast<std::size_t>(kBlockBytes), 0);
  for (std::int64_t at = 0; at < bytes; at += kBlockBytes)
    Put(fd, block.data(),
        static_cast<std::size_t>(
            std::min<std::int64_t>(bytes - at, kBlockBytes)));
}

// `bytes` written with fdatasync: dd's floor. Seconds.
double WriteFloor(const std::filesystem::path& dir, std::int64_t bytes) {
  const std::filesystem::path path = dir / "floor.bin";
  const auto t0 = Clock::now();
  const int fd = Create(path);
  PutZeros(fd, bytes);
  Sync(fd);
  close(fd);
  const double s = Seconds(Clock::now() - t0);
  std::filesystem::remove(path);
  return s;
}

// What WAL mode cannot do with less: the bytes written and synced once (the
// WAL), then read back and written and synced again (the checkpoint into the
// database file). Seconds.
double WriteTwiceFloor(const std::filesystem::path& dir, std::int64_t bytes) {
  const std::filesystem::path first = dir / "floor-wal.bin";
  const std::filesystem::path second = dir / "floor-db.bin";
  std::vector<char> block(static_cast<std::size_t>(kBlockBytes));
  const auto t0 = Clock::now();
  const int in = Create(first);
  const int out = Create(second);
  PutZeros(in, bytes);
  Sync(in);
  for (std::int64_t at = 0; at < bytes; at += kBlockBytes) {
    const auto n = static_cast<std::size_t>(
        std::min<std::int64_t>(bytes - at, kBlockBytes));
    if (pread(in, block.data(), n, at) != static_cast<ssize_t>(n))
      Fail("pread: " + std::string(strerror(errno)));
    Put(out, block.data(), n);
  }
  Sync(out);
  close(in);
  close(out);
  const double s = Seconds(Clock::now() - t0);
  std::filesystem::remove(first);
  std::filesystem::remove(second);
  return s;
}

// A whole number for `flag`, or the run fails naming it.
std::int64_t Number(const std::string& flag, const char* text) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || v < 0)
    Fail(flag + " wants a whole number >= 0, got '" + text + "'");
  return v;
}

struct Chunk {
  std::vector<std::int16_t> samples;  // kept only when stored uncompressed
  std::unique_ptr<EncodedChunk> encoded;
};

int Run(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr,
                 "usage: scan_store_replay SOURCE_DB DEST_DIR [--store "
                 "file|main] [--commit-mib M] [--page-size BYTES] "
                 "[--chunk-records N] [--restart-mib M] [--interval-ms T] "
                 "[--job ID]\n");
    return 2;
  }
  if ((argc - 3) % 2 != 0) Fail(std::string(argv[argc - 1]) + " wants a value");
  const std::string source_path = argv[1];
  const std::filesystem::path dest_dir = argv[2];
  int page_size = kDefaultPageSize;  // 0: SQLite's (4096)
  std::size_t chunk_records = 0;     // 0: as stored
  std::int64_t restart_mib = 64;
  int interval_ms = 50;
  std::optional<std::string> job_arg;
  bool scan_file = true;
  std::size_t commit_bytes = kScanCommitBytes;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--page-size") {
      page_size = static_cast<int>(Number(flag, argv[i + 1]));
    } else if (flag == "--chunk-records") {
      chunk_records = static_cast<std::size_t>(Number(flag, argv[i + 1]));
    } else if (flag == "--restart-mib") {
      restart_mib = Number(flag, argv[i + 1]);
    } else if (flag == "--interval-ms") {
      interval_ms = static_cast<int>(Number(flag, argv[i + 1]));
    } else if (flag == "--store") {
      const std::string store = argv[i + 1];
      if (store != "file" && store != "main")
        Fail("--store is file or main, not " + store);
      scan_file = store == "file";
    } else if (flag == "--commit-mib") {
      commit_bytes = static_cast<std::size_t>(Number(flag, argv[i + 1])) << 20;
    } else if (flag == "--job") {
      job_arg = argv[i + 1];
    } else {
      Fail("unknown option " + flag);
    }
  }

  // The source scan, encoded chunk by chunk as the workers would.
  OpenOptions read_only;
  read_only.mode = OpenOptions::Mode::kReadOnly;
  Database source(source_path, read_only);
  std::string job_id;
  if (job_arg) {
    job_id = *job_arg;
  } else {
    Statement s(source, "SELECT job_id FROM scans ORDER BY created_at LIMIT 1");
    if (!s.Step()) Fail(source_path + " holds no scan");
    job_id = s.ColumnText(0);
  }
  ScanRepository source_scans(source);
  const std::optional<ScanInfo> info = source_scans.Info(job_id);
  if (!info) Fail("job " + job_id + " has no scan in " + source_path);
  std::vector<Chunk> chunks;
  std::int64_t bytes = 0;
  const auto spr = static_cast<std::size_t>(info->samples_per_record);
  std::vector<ScanRecord> pending_records;
  std::vector<std::int16_t> pending_samples;
  std::int64_t pending_first = 0;
  auto encode = [&](std::int64_t first, std::span<const ScanRecord> records,
                    std::span<const std::int16_t> samples) {
    Chunk chunk;
    chunk.encoded = std::make_unique<EncodedChunk>();
    if (info->compression == SampleCompression::kNone) {
      chunk.samples.assign(samples.begin(), samples.end());
      samples = chunk.samples;
    }
    chunk.encoded->Encode(first, records, samples, info->compression,
                          info->zstd_level);
    bytes += static_cast<std::int64_t>(chunk.encoded->packed_records().size() +
                                       chunk.encoded->stored_samples().size());
    chunks.push_back(std::move(chunk));
  };
  source_scans.ForEachChunk(job_id, [&](const ScanChunkView& view) {
    if (chunk_records == 0) {
      encode(view.first_record, view.records, view.samples);
      return;
    }
    for (std::size_t i = 0; i < view.records.size(); ++i) {
      if (pending_records.empty())
        pending_first = view.first_record + static_cast<std::int64_t>(i);
      pending_records.push_back(view.records[i]);
      pending_samples.insert(pending_samples.end(),
                             view.samples.begin() + i * spr,
                             view.samples.begin() + (i + 1) * spr);
      if (pending_records.size() == chunk_records) {
        encode(pending_first, pending_records, pending_samples);
        pending_records.clear();
        pending_samples.clear();
      }
    }
  });
  if (!pending_records.empty())
    encode(pending_first, pending_records, pending_samples);
  if (chunks.empty()) Fail("job " + job_id + " has no stored chunk");

  const double floor_before = WriteFloor(dest_dir, bytes);

  // The replay, as the storing thread writes.
  const std::filesystem::path dest = dest_dir / "replay.db";
  const ScanFiles files(dest.string());
  for (const char* suffix : {"", "-wal", "-shm"})
    std::filesystem::remove(dest.string() + suffix);
  std::filesystem::remove_all(files.directory());
  OpenOptions create;
  create.page_size = page_size;
  Database db = OpenAndMigrate(dest.string(), create);
  JobRepository jobs(db);
  NewJob new_job;
  new_job.mode = "through_transmission";
  new_job.request_json = "{}";
  new_job.points_total = info->records_expected;
  const std::string id = jobs.Insert(new_job).id;
  std::optional<Database> file;
  if (scan_file) file = files.OpenForWriting(id);
  Database& scan_db = file ? *file : db;
  ScanRepository scans(scan_db);
  scans.Create(id, info->settings_json, info->samples_per_record,
               info->records_expected, info->compression, info->zstd_level);

  const auto t0 = Clock::now();
  const double cpu0 = ThreadCpuSeconds();
  std::int64_t stored = 0;
  std::size_t transactions = 0;
  double commits_s = 0.0, commit_cpu_s = 0.0;
  {
    BackgroundCheckpointer checkpointer(
        db, std::chrono::milliseconds(interval_ms), restart_mib << 20);
    auto last_progress = t0;
    std::optional<Transaction> tx;
    std::size_t pending_bytes = 0;
    for (std::size_t c = 0; c < chunks.size(); ++c) {
      const EncodedChunk& chunk = *chunks[c].encoded;
      if (!tx) tx.emplace(scan_db);
      scans.AppendEncoded(id, chunk);
      stored =
          chunk.first_record() + static_cast<std::int64_t>(chunk.records());
      pending_bytes +=
          chunk.packed_records().size() + chunk.stored_samples().size();
      const bool last = c + 1 == chunks.size();
      if (scan_file && pending_bytes < commit_bytes && !last) continue;
      const std::string checkpoint =
          "{\"records\":" + std::to_string(stored) + "}";
      if (!scan_file) jobs.SaveCheckpoint(id, checkpoint);
      tx->Commit();
      tx.reset();
      pending_bytes = 0;
      ++transactions;
      if (scan_file) jobs.SaveCheckpoint(id, checkpoint);
      const auto now = Clock::now();
      if (now - last_progress >= std::chrono::milliseconds(100)) {
        last_progress = now;
        jobs.UpdateProgress(id, stored, info->records_expected,
                            static_cast<double>(stored) /
                                static_cast<double>(info->records_expected));
      }
    }
    commits_s = Seconds(Clock::now() - t0);
    commit_cpu_s = ThreadCpuSeconds() - cpu0;
  }
  // The rest of the WAL into the file, synced (the scan file's commits are).
  if (!scan_file) db.Checkpoint();
  const double durable_s = Seconds(Clock::now() - t0);

  const double floor_after = WriteFloor(dest_dir, bytes);
  const double twice_s = WriteTwiceFloor(dest_dir, bytes);
  const double floor_s = 0.5 * (floor_before + floor_after);
  const std::optional<ScanInfo> replayed = scans.Info(id);
  if (!replayed || replayed->records_stored != stored ||
      stored != info->records_stored)
    Fail("the replay stored " +
         std::to_string(replayed ? replayed->records_stored : 0) +
         " records of " + std::to_string(info->records_stored));
  struct stat st {};
  stat(scan_file ? files.PathOf(id).c_str() : dest.c_str(), &st);

  const double mb = static_cast<double>(bytes) / 1e6;
  std::printf(
      "storage replay, %lld records in %zu chunks and %zu transactions "
      "(samples: %s), %lld B pages, %s\n",
      static_cast<long long>(stored), chunks.size(), transactions,
      std::string(ToString(info->compression)).c_str(),
      static_cast<long long>(scan_db.QueryInt64("PRAGMA page_size")),
      scan_file ? "scan file (rollback journal)" : "main database (WAL)");
  std::printf("  bytes                  %8.1f MB (file %.1f MB)\n", mb,
              static_cast<double>(st.st_size) / 1e6);
  std::printf(
      "  committed              %8.2f s   %8.0f A-scans/s  %7.1f MB/s  (CPU "
      "%.2f s, %.2f us/A-scan)\n",
      commits_s, static_cast<double>(stored) / commits_s, mb / commits_s,
      commit_cpu_s, 1e6 * commit_cpu_s / static_cast<double>(stored));
  std::printf(
      "  in the file, synced    %8.2f s   %8.0f A-scans/s  %7.1f MB/s\n",
      durable_s, static_cast<double>(stored) / durable_s, mb / durable_s);
  std::printf("  floor (write+fdatasync)%8.2f s   (%.2f before, %.2f after)\n",
              floor_s, floor_before, floor_after);
  std::printf(
      "  written twice, synced  %8.2f s   (WAL then checkpoint: the least WAL "
      "mode can do)\n",
      twice_s);
  std::printf("  committed / floor      %8.2f\n", commits_s / floor_s);
  std::printf("  synced / floor         %8.2f\n", durable_s / floor_s);
  std::printf("  synced / written twice %8.2f\n", durable_s / twice_s);
  return 0;
}

}  // namespace
}  // namespace utcell::storage

int main(int argc, char** argv) {
  try {
    return utcell::storage::Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "scan_store_replay: %s\n", e.what());
    return 1;
  }
}
