#!/usr/bin/env bash
# Installs the Debian packages utcell needs, and only those that are missing.
#   scripts/install-deps.sh            build + run (compiler, libraries)
#   scripts/install-deps.sh --test     also what the tests, checks and fuzzers use
#   scripts/install-deps.sh --bench    also what the benchmark scripts use (nginx, wrk)
#   scripts/install-deps.sh --runtime  only the shared libraries the server needs
set -euo pipefail

build=(g++ cmake make pkg-config libeigen3-dev libboost1.81-dev nlohmann-json3-dev libjs-three
       libopencv-core-dev libopencv-imgproc-dev libpng-dev
       libsqlite3-dev prometheus-cpp-dev libzstd-dev libxxhash-dev libzip-dev libhdf5-dev zlib1g-dev
       googletest libgtest-dev libgmock-dev libbenchmark-dev jq python3-h5py)
# clang + its runtime libraries (libFuzzer, ASan, UBSan: only recommended by
# clang, so named here) for the bounded fuzz step of scripts/test.sh; Node.js
# and npm for the API contract (tests/contract; npm only where no npm is on
# PATH: a nodejs package that carries its own npm conflicts with Debian's);
# Chromium, its chromedriver and python3-selenium for the viewer's browser test
# (tests/browser). libjs-three (build) is the three.js the viewer embeds.
# python3-h5py (a build package: the README's walkthrough opens the NDE file) and
# python3-jsonschema read the NDE export back (tests/nde).
test_extra=(clang-format sqlite3 curl ccache clang libclang-rt-dev nodejs
            chromium chromium-driver python3-selenium python3-jsonschema $(command -v npm >/dev/null || echo npm))
bench_extra=(nginx-light wrk procps jq)
runtime=(libsqlite3-0 libzstd1 libxxhash0 libzip4 libopencv-core406 libopencv-imgproc406 libpng16-16
         libprometheus-cpp-core1.0 libhdf5-103-1 curl)

want=()
case "${1:-}" in
  --runtime) want=("${runtime[@]}") ;;
  --test) want=("${build[@]}" "${test_extra[@]}") ;;
  --bench) want=("${build[@]}" "${test_extra[@]}" "${bench_extra[@]}") ;;
  "") want=("${build[@]}") ;;
  *) echo "usage: $0 [--test|--bench|--runtime]" >&2; exit 2 ;;
esac

missing=()
for p in "${want[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" ||
    missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#want[@]} packages present"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
echo "install-deps: installing ${missing[*]}"
$sudo apt-get update -qq
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends \
  "${missing[@]}" >/dev/null
echo "install-deps: done"
