#!/usr/bin/env bash
# Builds the libFuzzer targets in the instrumented tree ./build-fuzz
# (scripts/sanitized-build.sh: clang, ASan+UBSan) and runs each for a bounded
# time as ctest tests (label "fuzz"), one per core.
# Usage: scripts/fuzz.sh [seconds-per-target] (default 20). A crash leaves its
# reproducer (crash-*/leak-*/timeout-*) in build-fuzz/fuzz/ and fails the
# script. See docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "usage: $0 [seconds-per-target]" >&2; exit 2; }
targets=(fuzz_block_frame fuzz_register_decode fuzz_config fuzz_control_request fuzz_calibration
         fuzz_device_description fuzz_command_reply fuzz_stream_parser)
bash scripts/sanitized-build.sh -DSTANDCAL_FUZZ_SECONDS="$seconds" -- "${targets[@]}"
# Each target is a single-process libFuzzer run: one per core.
cd build-fuzz && ctest -L fuzz --output-on-failure -j"$(nproc)"
