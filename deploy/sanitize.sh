#!/usr/bin/env bash
# The simulation library (common/) and its unit and functional tests built
# with AddressSanitizer and UndefinedBehaviorSanitizer into ./build-sanitize,
# then run: any memory error, leak or undefined behaviour fails the run
# (issue 13; CI runs it after the main tests). The farm (DDS, SQLite) is not
# part of this build: its processes are covered by the end-to-end tests.
# Extra arguments go to ctest (e.g. -R Golden).
set -euo pipefail
cd "$(dirname "$0")/.."
flags="-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined"
cmake -S . -B build-sanitize -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCAFARM_BUILD_FARM=OFF -DCAFARM_BUILD_BENCH=OFF \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" >/dev/null
cmake --build build-sanitize -j"$(nproc)" --target cafarm_unit_tests cafarm_functional_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize -L "unit|functional" -j"$(nproc)" --output-on-failure "$@"
