#!/usr/bin/env bash
# The one instrumented build of the simulation library (./build-sanitize):
# clang with AddressSanitizer, UndefinedBehaviorSanitizer and libFuzzer's
# coverage instrumentation, the farm (DDS, SQLite) left out: its processes
# are covered by the end-to-end tests. deploy/sanitize.sh builds the unit and
# functional tests in it, deploy/fuzz.sh the fuzz targets.
#   deploy/sanitized-build.sh TARGET...
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -eq 0 ]; then
  echo "sanitized-build.sh: name the targets to build (e.g. cafarm_unit_tests fuzz_sweep)" >&2
  exit 2
fi
flags="-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCAFARM_BUILD_FARM=OFF -DCAFARM_BUILD_BENCH=OFF -DCAFARM_BUILD_FUZZ=ON \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build-sanitize -j"$(nproc)" --target "$@"
