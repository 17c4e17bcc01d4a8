#!/usr/bin/env bash
# The simulation library's unit and functional tests in the instrumented build
# (deploy/sanitized-build.sh: clang, ASan, UBSan), then run: any memory error,
# leak or undefined behaviour fails the run (issue 13; CI runs it after the
# main tests). Extra arguments go to ctest (e.g. -R Golden).
set -euo pipefail
cd "$(dirname "$0")/.."
deploy/sanitized-build.sh cafarm_unit_tests cafarm_functional_tests
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
ctest --test-dir build-sanitize -L "unit|functional" -E '^tools\.' -j"$(nproc)" --output-on-failure "$@"
