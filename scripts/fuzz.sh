#!/usr/bin/env bash
# Builds the libFuzzer targets of tests/fuzz with clang (ASan + UBSan, coverage
# instrumentation on every utcell library) and runs each for SECONDS (default
# 60) from its seed corpus. Prints the executions, exec/s and coverage of each
# run and any crash; exits non-zero when a target crashed, leaked, timed out or
# broke an oracle (the crashing input is left as crash-*/leak-*/timeout-* in
# the run's artifact directory: add it to tests/fuzz/corpus/<target>/ as a
# regression input).
#
#   scripts/fuzz.sh [SECONDS]
# Environment: FUZZ_BUILD_DIR (default build/fuzz), FUZZ_TARGETS (default all
# five), FUZZ_JOBS (build parallelism, default 1), FUZZ_WORK (where the grown
# corpora and artifacts go, default $FUZZ_BUILD_DIR/runs).
set -euo pipefail

seconds="${1:-60}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${FUZZ_BUILD_DIR:-$root/build/fuzz}"
targets="${FUZZ_TARGETS:-job_request stl cam_csv http val3_reader}"
jobs="${FUZZ_JOBS:-1}"
work="${FUZZ_WORK:-$build/runs}"

command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found" >&2; exit 2; }

# Its own build directory: the instrumentation reaches every utcell library.
cmake -S "$root" -B "$build" -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo -DUTCELL_FUZZ=ON \
  -DUTCELL_BUILD_TESTS=OFF -DUTCELL_BUILD_BENCH=OFF >/dev/null
build_targets=()
for t in $targets; do build_targets+=("fuzz_$t"); done
cmake --build "$build" --target "${build_targets[@]}" -j"$jobs"

status=0
summary=()
for t in $targets; do
  bin="$(find "$build" -type f -name "fuzz_$t" -perm -u+x | head -n1)"
  [[ -n "$bin" ]] || { echo "fuzz.sh: fuzz_$t was not built" >&2; exit 2; }
  corpus="$work/$t/corpus"
  artifacts="$work/$t/artifacts/"
  mkdir -p "$corpus" "$artifacts"
  log="$work/$t/fuzz.log"
  echo "== fuzz_$t for ${seconds}s (corpus $corpus, seeds tests/fuzz/corpus/$t)"
  set +e
  # New inputs go to the first corpus directory (the work copy); the seeds
  # in the source tree are only read. -timeout: an input running longer than
  # 10 s is a finding (a hang for a request).
  ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=1" \
  UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1" \
    "$bin" "$corpus" "$root/tests/fuzz/corpus/$t" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 \
      -max_len=65536 -print_final_stats=1 \
      -artifact_prefix="$artifacts" >"$log" 2>&1
  rc=$?
  set -e
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' | tail -n1 || true)"
  speed="$(grep -o 'exec/s: *[0-9]*' "$log" | tail -n1 | grep -o '[0-9]*$' || true)"
  cov="$(grep -o 'cov: *[0-9]*' "$log" | tail -n1 | grep -o '[0-9]*$' || true)"
  ft="$(grep -o 'ft: *[0-9]*' "$log" | tail -n1 | grep -o '[0-9]*$' || true)"
  units="$(ls "$corpus" | wc -l)"
  line="fuzz_$t: ${execs:-?} executions, ${speed:-?} exec/s, cov ${cov:-?}, ft ${ft:-?}, corpus $units new files"
  if [[ $rc -ne 0 ]]; then
    status=1
    line="$line — FAILED (exit $rc)"
    echo "$line"
    grep -E 'ERROR|FUZZ ORACLE|SUMMARY|Test unit written|runtime error|uncaught|^status|^\{' "$log" | head -n 20 || true
    ls -1 "$artifacts"
  else
    echo "$line"
  fi
  summary+=("$line")
done
echo "== summary (${seconds}s each)"
printf '%s\n' "${summary[@]}"
exit $status
