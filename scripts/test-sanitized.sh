#!/usr/bin/env bash
# Builds standcal with AddressSanitizer + UBSan (-DSTANDCAL_SANITIZE=ON) in
# ./build-asan and runs the suite's short cases (ctest label "short"; the
# cases tagged [long] run in the normal stage only, see below). Extra
# arguments go to ctest.
# Any ASan report, UBSan report (no recovery) or leak fails the test it happens in.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
# -O1 -g1: line tables are all a sanitizer report needs, and they halve the
# build of the Eigen-heavy estimator against -O2 -g.
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTANDCAL_SANITIZE=ON \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# Cases tagged [long] (label "long": whole plan searches on fine grids, whole
# fault-campaign and guarantee runs, the per-format variants of the e2e run;
# tests/CMakeLists.txt) run in the normal stage only: the code they run is
# exercised under the sanitizers by the short cases, on smaller grids and
# single faults. STANDCAL_SANITIZED_ALL=1 runs every case.
labels=(-L short)
[ "${STANDCAL_SANITIZED_ALL:-0}" = 1 ] && labels=()
cd build-asan && ctest --output-on-failure -j"$(nproc)" "${labels[@]}" "$@"
