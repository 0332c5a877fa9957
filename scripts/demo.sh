#!/usr/bin/env bash
# The main job: installs dependencies, builds, and computes the seed paper's
# optimal calibration plan (table of targets and guaranteed errors, plan.yaml,
# admissible.svg in ./out/paper-2022).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
./build/bin/standcal plan --config config/paper-2022.yaml --out out/paper-2022
