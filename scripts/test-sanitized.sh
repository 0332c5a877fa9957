#!/usr/bin/env bash
# Builds standcal with AddressSanitizer + UBSan (-DSTANDCAL_SANITIZE=ON) in
# ./build-asan and runs the whole test suite (ctest). Extra arguments go to ctest.
# Any ASan report, UBSan report (no recovery) or leak fails the test it happens in.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSTANDCAL_SANITIZE=ON >/dev/null
cmake --build build-asan -j"$(nproc)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$PWD/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
cd build-asan && ctest --output-on-failure -j"$(nproc)" "$@"
