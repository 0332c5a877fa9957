#!/usr/bin/env bash
# Builds standcal with AddressSanitizer + UBSan (-DSTANDCAL_SANITIZE=ON) in
# ./build-asan and runs the test suite (ctest) but for six long plan-search
# cases (below). Extra arguments go to ctest.
# Any ASan report, UBSan report (no recovery) or leak fails the test it happens in.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTANDCAL_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
# The six longest pure-computation cases of the plan search (a minute each
# here, several under the sanitizers) run in the normal stage only: the same
# joint-plan code is exercised under the sanitizers by the other joint-plan
# cases, on smaller grids. STANDCAL_SANITIZED_ALL=1 runs every case.
heavy='joint plan at tolerance 0 is minimal|whole-grid exchange at tolerance 0.05|joint plan at tolerance 0.05: within|the tolerance is checked, not trusted|Clp and Ipopt agree to 1e-6|fast and Clp agree on the paper'
exclude=()
[ "${STANDCAL_SANITIZED_ALL:-0}" = 1 ] || exclude=(-E "$heavy")
cd build-asan && ctest --output-on-failure -j"$(nproc)" "${exclude[@]}" "$@"
