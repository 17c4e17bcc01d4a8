#!/usr/bin/env bash
# The simulation library's unit and functional tests in the instrumented build
# (deploy/sanitized-build.sh: clang, ASan, UBSan), then run: any memory error,
# leak or undefined behaviour fails the run (issue 13; CI runs it after the
# main tests with --quick). Extra arguments go to ctest (e.g. -R Golden).
#   deploy/sanitize.sh [--quick] [CTEST ARGUMENTS]
# --quick leaves out the two longest comparisons of the improved deliberative
# logic: FastDetection.* (60 encounters: 120 TPX jobs and 60 reactive) and
# TrackLossClearance.* (30 encounters: 120 TPX jobs), 20 s and 21 s in the
# Release build on the 2 loaded cores (2026-12-22), several times that under
# ASan (not measured); every model they run is in the other tests too.
set -euo pipefail
cd "$(dirname "$0")/.."
exclude='^tools\.'   # the Python tools' tests: nothing to instrument
# The literal digests of tests/pinned_digests.hpp are the bits of the default build (GCC,
# Release); this clang build's may differ in a last bit, as the golden suite's tolerance allows.
exclude="$exclude|^PinnedSweepDigest\."
if [ "${1:-}" = "--quick" ]; then
  exclude="$exclude|^FastDetection\.|^TrackLossClearance\."
  shift
fi
deploy/sanitized-build.sh cafarm_unit_tests cafarm_functional_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize -L "unit|functional" -E "$exclude" -j"$(nproc)" --output-on-failure "$@"
