#!/usr/bin/env bash
# Configures and builds standcal in ./build (Release with debug info).
#   build.sh                  everything: the programs, the tests, the benches
#   build.sh TARGET...        only those targets and what they need
#                             (demo.sh: standcal standsim)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
if [ "$#" -gt 0 ]; then
  cmake --build build -j"$(nproc)" --target "$@"
else
  cmake --build build -j"$(nproc)"
fi
