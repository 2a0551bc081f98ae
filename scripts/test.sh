#!/usr/bin/env bash
# Installs what is missing, checks formatting, then builds and runs every test in the
# release preset and in the debug-asan preset (AddressSanitizer + UBSan), then runs
# each libFuzzer target for a bounded time (FUZZ_SECONDS, default 30 s each: about
# 2 min for the four; 0 skips the step) from its seed corpus.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh --test
scripts/check-format.sh
for preset in release debug-asan; do
  echo "=== $preset"
  cmake --preset "$preset"
  cmake --build --preset "$preset"
  ctest --preset "$preset"
done
echo "=== fuzz (${FUZZ_SECONDS:-30} s per target)"
if [ "${FUZZ_SECONDS:-30}" != 0 ]; then
  FUZZ_JOBS="${FUZZ_JOBS:-2}" scripts/fuzz.sh "${FUZZ_SECONDS:-30}"
fi
