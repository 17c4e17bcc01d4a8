#!/usr/bin/env bash
# Fuzzes what a campaign takes from outside (issues 13 and 26) with libFuzzer:
# the sweep parser, the worker's job-spec parser, the coordinator's check of a
# result's typed fields and time, the coordinator's check of a worker status
# and the worker's intake of a job batch, each for SECONDS (default 60), with AddressSanitizer and
# UndefinedBehaviorSanitizer on the instrumented simulation library
# (deploy/sanitized-build.sh: clang, Debian's libclang-rt-14-dev); the
# seed corpora are in tests/fuzz/corpus/. Any crash, hang (> 10 s on one
# input), leak or undefined behaviour fails the run and leaves its input as
# build-sanitize/<target>-crash-*. CI runs it after the tests.
#   deploy/fuzz.sh [SECONDS]
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
if ! [[ "$seconds" =~ ^[0-9]+$ ]] || [ "$seconds" -lt 1 ]; then
  echo "fuzz.sh: SECONDS must be a whole number >= 1, got '$seconds'" >&2
  exit 2
fi
deploy/sanitized-build.sh fuzz_sweep fuzz_job_spec fuzz_result fuzz_status fuzz_job_batch
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
status=0
for target in sweep job_spec result status job_batch; do
  corpus="build-sanitize/corpus-$target"   # grows from the checked-in seeds; the seeds stay unchanged
  mkdir -p "$corpus"
  echo "fuzz.sh: fuzz_$target for $seconds s"
  if ! build-sanitize/bin/fuzz_$target -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len=65536 \
       -print_final_stats=1 -artifact_prefix="build-sanitize/$target-" "$corpus" "tests/fuzz/corpus/$target" \
       > "build-sanitize/fuzz_$target.log" 2>&1; then
    echo "fuzz.sh: fuzz_$target FAILED (build-sanitize/fuzz_$target.log, inputs build-sanitize/$target-*):" >&2
    tail -40 "build-sanitize/fuzz_$target.log" >&2
    status=1
  else
    grep -E "stat::number_of_executed_units|cov:" "build-sanitize/fuzz_$target.log" | tail -2
  fi
done
exit $status
