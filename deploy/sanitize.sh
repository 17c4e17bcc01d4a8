#!/usr/bin/env bash
# The simulation library's unit and functional tests in the instrumented build
# (deploy/sanitized-build.sh: clang, ASan, UBSan), then run: any memory error,
# leak or undefined behaviour fails the run (issue 13; CI runs it after the
# main tests with --quick). Extra arguments go to ctest (e.g. -R Golden).
#   deploy/sanitize.sh [--quick] [CTEST ARGUMENTS]
# --quick leaves out the two whole-campaign comparisons (FastDetection.*,
# TrackLossClearance.*: 1900-encounter runs of TPX, about 8 min each under
# ASan on 2 cores); every model they run is in the other tests too.
set -euo pipefail
cd "$(dirname "$0")/.."
exclude='^tools\.'   # the Python tools' tests: nothing to instrument
if [ "${1:-}" = "--quick" ]; then
  exclude="$exclude|^FastDetection\.|^TrackLossClearance\."
  shift
fi
deploy/sanitized-build.sh cafarm_unit_tests cafarm_functional_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize -L "unit|functional" -E "$exclude" -j"$(nproc)" --output-on-failure "$@"
