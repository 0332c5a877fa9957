#!/usr/bin/env bash
# Builds what it runs in the instrumented tree ./build-fuzz
# (scripts/sanitized-build.sh: clang 14, AddressSanitizer + UBSan, shared with
# the fuzz stage; target `sanitized_tests`) and runs the suite's short cases
# of the sanitized parts there (ctest label "short"; the cases tagged [long]
# and those labelled "normal-only" run in the normal stage only, see below).
# Extra arguments go to ctest.
# Any ASan report, UBSan report (no recovery) or leak fails the test it happens in.
set -euo pipefail
cd "$(dirname "$0")/.."
if [ "${STANDCAL_SANITIZED_ALL:-0}" = 1 ]; then
  bash scripts/sanitized-build.sh
else
  bash scripts/sanitized-build.sh sanitized_tests
fi
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# Cases tagged [long] (label "long": whole plan searches on fine grids, whole
# fault-campaign and guarantee runs, the per-format variants of the e2e run;
# tests/CMakeLists.txt) run in the normal stage only: the code they run is
# exercised under the sanitizers by the short cases, on smaller grids and
# single faults. The short cases of the run loop (in-process) and of the e2e
# runs are labelled "normal-only" (tests/CMakeLists.txt,
# STANDCAL_SANITIZED_TESTS): they drive the same parsers, drivers, store and
# control code the sanitized cases drive, at three to five times the cost
# under ASan. STANDCAL_SANITIZED_ALL=1 builds and runs every case.
labels=(-L '^short$')
[ "${STANDCAL_SANITIZED_ALL:-0}" = 1 ] && labels=()
cd build-fuzz && ctest --output-on-failure -j"$(nproc)" "${labels[@]}" "$@"
