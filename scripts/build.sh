#!/usr/bin/env bash
# Configures and builds standcal in ./build (optimised, -O2, with line
# tables: -g1 gives a crash's backtrace with file and line at about two
# thirds of the compile time full debug info costs).
#   build.sh                  everything: the programs, the tests, the benches
#   build.sh TARGET...        only those targets and what they need
#                             (demo.sh: standcal standsim)
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" >/dev/null
if [ "$#" -gt 0 ]; then
  cmake --build build -j"$(nproc)" --target "$@"
else
  cmake --build build -j"$(nproc)"
fi
