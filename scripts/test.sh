#!/usr/bin/env bash
# Installs what is missing, checks formatting, then builds and runs every test in the
# release preset and in the debug-asan preset (AddressSanitizer + UBSan), then runs
# each libFuzzer target for a bounded time (FUZZ_SECONDS, default 15 s each: one minute
# for the four, which keeps the whole run well inside CI's 30 minutes on 2 cores; 0
# skips the step) from its seed corpus. Longer runs: scripts/fuzz.sh SECONDS.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --test
scripts/check-format.sh
for preset in release debug-asan; do
  echo "=== $preset"
  cmake --preset "$preset"
  cmake --build --preset "$preset"
  ctest --preset "$preset"
  if [ "$preset" = release ]; then
    echo "=== contract (redocly lint, dredd; tests/contract/run.sh)"
    tests/contract/run.sh build/release/server/utcell-server
  fi
done
echo "=== fuzz (${FUZZ_SECONDS:-15} s per target)"
if [ "${FUZZ_SECONDS:-15}" != 0 ]; then
  FUZZ_JOBS="${FUZZ_JOBS:-2}" scripts/fuzz.sh "${FUZZ_SECONDS:-15}"
fi
