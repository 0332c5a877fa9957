#!/usr/bin/env bash
# The fault-injection campaign of docs/reliability.md ("Fault injection"):
# builds standcal, standsim and the campaign driver in ./build (or $BUILD_DIR)
# and injects every fault class at least 20 times across short simulated runs
# of the real `standcal run`. Prints the table (and writes it to
# out/fault-campaign.md); exits 1 if any data was lost or a run ended neither
# recovered nor stopped safely. Run as root for the tmpfs classes (disk full,
# read-only data directory); they are skipped otherwise. About 20 minutes (the two warm-up rows, with the block settle, take ~11 of them)
# on 2 cores. Extra arguments go to the driver, e.g.
#   scripts/fault-campaign.sh --only Modbus,serial --scale 0.25 --seed 7 --jobs 2
set -euo pipefail
cd "$(dirname "$0")/.."
build="${BUILD_DIR:-build}"
bash scripts/install-deps.sh
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo >/dev/null
cmake --build "$build" -j"$(nproc)" --target standcal standsim fault_campaign
mkdir -p out
exec "$build/bin/fault_campaign" --markdown out/fault-campaign.md "$@"
