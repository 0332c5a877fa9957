#!/usr/bin/env bash
# Builds the libFuzzer targets (clang, ASan+UBSan) in ./build-fuzz and runs each
# for a bounded time as ctest tests (label "fuzz"). Usage: scripts/fuzz.sh [seconds-per-target]
# (default 20). A crash leaves its reproducer (crash-*/leak-*/timeout-*) in
# build-fuzz/fuzz/ and fails the script. See docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-20}"
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "usage: $0 [seconds-per-target]" >&2; exit 2; }
bash scripts/install-deps.sh
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DSTANDCAL_FUZZ=ON -DSTANDCAL_FUZZ_SECONDS="$seconds" >/dev/null
targets=(fuzz_block_frame fuzz_register_decode fuzz_config fuzz_control_request fuzz_calibration
         fuzz_device_description fuzz_command_reply fuzz_stream_parser)
cmake --build build-fuzz -j"$(nproc)" --target "${targets[@]}"
# Each target is a single-process libFuzzer run: one per core.
cd build-fuzz && ctest -L fuzz --output-on-failure -j"$(nproc)"
