// Storage throughput: 64 KiB blob inserts (one transaction per 256, as the
// runner writes A-scan chunks) and the latency of claiming the next queued job.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "storage/artifact_repository.h"
#include "storage/database.h"
#include "storage/job_repository.h"
#include "storage/migrations.h"
#include "storage/sample_codec.h"

namespace utcell::storage {
namespace {

constexpr std::size_t kBlobBytes = 64 * 1024;
constexpr int kPerTransaction = 256;

class ScratchFile {
 public:
  ScratchFile() {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "utcell_bench_XXXXXX")
            .string();
    if (mkdtemp(pattern.data()) == nullptr) std::abort();
    dir_ = pattern;
  }
  ~ScratchFile() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  std::string path() const { return (dir_ / "bench.db").string(); }

 private:
  std::filesystem::path dir_;
};

std::vector<std::byte> RandomBlob() {
  std::vector<std::byte> blob(kBlobBytes);
  std::mt19937 rng(1);
  for (std::byte& b : blob) b = static_cast<std::byte>(rng());
  return blob;
}

// Artifacts through the repository (hash + upsert), 256 per transaction.
void BM_ArtifactPut64KiB(benchmark::State& state) {
  ScratchFile file;
  Database db = OpenAndMigrate(file.path());
  JobRepository jobs(db);
  ArtifactRepository artifacts(db);
  const std::string job =
      jobs.Insert({.mode = "plan", .request_json = "{}"}).id;
  const std::vector<std::byte> blob = RandomBlob();
  std::int64_t n = 0;
  for (auto _ : state) {
    Transaction tx(db);
    for (int i = 0; i < kPerTransaction; ++i) {
      artifacts.Put(job, "chunk" + std::to_string(n++),
                    "application/octet-stream", blob);
    }
    tx.Commit();
  }
  state.SetItemsProcessed(state.iterations() * kPerTransaction);
  state.SetBytesProcessed(state.iterations() * kPerTransaction * kBlobBytes);
}
BENCHMARK(BM_ArtifactPut64KiB)->Unit(benchmark::kMillisecond)->UseRealTime();

// Plain prepared INSERT of a 64 KiB blob, 256 per transaction: the floor the
// A-scan chunk writer can reach.
void BM_RawBlobInsert64KiB(benchmark::State& state) {
  ScratchFile file;
  Database db(file.path());
  db.Execute(
      "CREATE TABLE chunks (seq INTEGER PRIMARY KEY, data BLOB NOT NULL)");
  const std::vector<std::byte> blob = RandomBlob();
  for (auto _ : state) {
    Transaction tx(db);
    for (int i = 0; i < kPerTransaction; ++i) {
      auto s = db.Cached("INSERT INTO chunks (data) VALUES (:data)");
      s->BindBlob(":data", blob);
      s->Run();
    }
    tx.Commit();
  }
  state.SetItemsProcessed(state.iterations() * kPerTransaction);
  state.SetBytesProcessed(state.iterations() * kPerTransaction * kBlobBytes);
}
BENCHMARK(BM_RawBlobInsert64KiB)->Unit(benchmark::kMillisecond)->UseRealTime();

// One ClaimNext (its own IMMEDIATE transaction and commit) on a file in WAL
// mode, with range(0) jobs already finished in the table.
void BM_ClaimNext(benchmark::State& state) {
  ScratchFile file;
  Database db = OpenAndMigrate(file.path());
  JobRepository jobs(db);
  constexpr int kRefill = 1000;
  auto refill = [&](int count, JobState final_state) {
    Transaction tx(db);
    for (int i = 0; i < count; ++i) {
      JobRecord j =
          jobs.Insert({.mode = "through_transmission", .request_json = "{}"});
      if (final_state != JobState::kQueued) jobs.SetState(j.id, final_state);
    }
    tx.Commit();
  };
  refill(static_cast<int>(state.range(0)), JobState::kCompleted);
  refill(kRefill, JobState::kQueued);
  int left = kRefill;
  for (auto _ : state) {
    if (left == 0) {
      state.PauseTiming();
      refill(kRefill, JobState::kQueued);
      left = kRefill;
      state.ResumeTiming();
    }
    benchmark::DoNotOptimize(jobs.ClaimNext());
    --left;
  }
}
BENCHMARK(BM_ClaimNext)->Arg(0)->Arg(100000)->Unit(benchmark::kMicrosecond);

// Bit packing of A-scans as the scan stores them: 1024 records of 1000
// samples, a tone burst of 3000 counts in noise of 2 counts rms (what the
// emulated digitizer gives; 3-5 bits a sample away from the pulse).
std::vector<std::int16_t> AscanChunk() {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 2.0);
  std::vector<std::int16_t> x(1024 * 1000);
  for (std::size_t i = 0; i < x.size(); ++i) {
    const double t = (static_cast<double>(i % 1000) - 500.0) / 50.0;  // µs
    const double pulse =
        3000.0 * std::exp(-t * t / 0.5) * std::cos(2 * M_PI * 2.25 * t);
    x[i] = static_cast<std::int16_t>(std::lround(pulse + noise(rng)));
  }
  return x;
}

void BM_BitpackEncode(benchmark::State& state) {
  const std::vector<std::int16_t> x = AscanChunk();
  std::vector<std::byte> out(BitpackBound(x.size()));
  std::size_t bytes = 0;
  for (auto _ : state) {
    bytes = BitpackEncode(x, out);
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(x.size()));
  state.counters["ratio"] = 2.0 * static_cast<double>(x.size()) / bytes;
}
BENCHMARK(BM_BitpackEncode)->Unit(benchmark::kMicrosecond);

void BM_BitpackDecode(benchmark::State& state) {
  const std::vector<std::int16_t> x = AscanChunk();
  std::vector<std::byte> in(BitpackBound(x.size()));
  in.resize(BitpackEncode(x, in));
  std::vector<std::int16_t> out(x.size());
  for (auto _ : state) {
    BitpackDecode(in, out);
    benchmark::DoNotOptimize(out.data());
  }
  if (out != x) state.SkipWithError("the round trip changed the samples");
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(x.size()));
}
BENCHMARK(BM_BitpackDecode)->Unit(benchmark::kMicrosecond);

// The imaging's gate pass: the 115 samples of the tube's gate (2.3 µs at
// 50 MHz) around the pulse of each 1000-sample record decoded alone.
void BM_BitpackDecodeGateWindow(benchmark::State& state) {
  const std::vector<std::int16_t> x = AscanChunk();
  std::vector<std::byte> in(BitpackBound(x.size()));
  in.resize(BitpackEncode(x, in));
  std::vector<std::int16_t> out(x.size());
  constexpr std::size_t kFirst = 443, kCount = 115;
  for (auto _ : state) {
    BitpackDecodeWindow(in, out, 1000, kFirst, kCount);
    benchmark::DoNotOptimize(out.data());
  }
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (i % 1000 >= kFirst && i % 1000 < kFirst + kCount && out[i] != x[i]) {
      state.SkipWithError("the window's samples differ");
      break;
    }
  }
  state.SetItemsProcessed(state.iterations() *
                          static_cast<std::int64_t>(x.size()));
}
BENCHMARK(BM_BitpackDecodeGateWindow)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace utcell::storage

BENCHMARK_MAIN();
