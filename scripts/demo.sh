#!/usr/bin/env bash
# The main job: installs dependencies, builds, and runs a full simulated
# calibration with config/demo.yaml (the built-in simulator stands in for the
# stand and the block, over loopback Modbus TCP and a pty). Prints progress and
# ends with a table of estimates vs the simulator's true values and bounds.
# The run's files (report.yaml, report.html, ...) go to out/demo/<run-id>/.
set -euo pipefail
cd "$(dirname "$0")/.."
# Only the two programs the demo runs: the tests are built by scripts/test.sh.
bash scripts/build.sh standcal standsim
rm -rf out/demo
./build/bin/standcal run --config config/demo.yaml --data-dir out/demo
