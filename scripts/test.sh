#!/usr/bin/env bash
# Installs what is missing, checks formatting, then builds and runs every test in the
# release preset and in the debug-asan preset (AddressSanitizer + UBSan).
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
