#!/usr/bin/env bash
# Configures and builds the one instrumented tree, ./build-fuzz: clang 14,
# ASan + UBSan (no recovery) on every target, libFuzzer coverage on the
# parsers (-fsanitize=fuzzer-no-link with fuzz/coverage-ignorelist.txt),
# -O1 with line tables (all a sanitizer report needs). The fuzz stage
# (scripts/fuzz.sh) builds the libFuzzer targets in it, the sanitized stage
# (scripts/test-sanitized.sh) everything else, so the two share one build.
#   scripts/sanitized-build.sh [cmake-args --] [target...]   (no target: all)
set -euo pipefail
cd "$(dirname "$0")/.."
extra=()
if [[ " $* " == *" -- "* ]]; then
  while [ "$1" != -- ]; do extra+=("$1"); shift; done
  shift
fi
bash scripts/install-deps.sh
cmake -S . -B build-fuzz -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DSTANDCAL_FUZZ=ON -DSTANDCAL_BENCH=OFF "${extra[@]}" >/dev/null
if [ $# -gt 0 ]; then
  cmake --build build-fuzz -j"$(nproc)" --target "$@"
else
  cmake --build build-fuzz -j"$(nproc)"
fi
