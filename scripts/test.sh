#!/usr/bin/env bash
# The one test command (README, CI's .ci/run): installs dependencies, then runs
# three stages, each of which must pass:
#   normal     build (./build) and the whole ctest suite
#   fuzz       the libFuzzer targets, each for STANDCAL_FUZZ_SECONDS
#              (default 30) as ctest tests, in ./build-fuzz (scripts/fuzz.sh)
#   sanitized  the suite's short cases under ASan+UBSan, in the same
#              ./build-fuzz (clang; scripts/test-sanitized.sh)
# Every case runs once: with the sanitized stage selected, the normal stage
# runs the cases not labelled "short" (the [long] ones, and any test outside
# the two labels), the sanitized stage the short ones; without it, the
# normal stage runs them all.
# STANDCAL_TEST_STAGES picks stages (default "normal fuzz sanitized"), e.g.
# STANDCAL_TEST_STAGES=normal for a quick local check. Extra arguments go to
# ctest in the normal and sanitized stages (e.g. -R run). Each stage's wall
# time is printed at the end; docs/reliability.md lists measured times.
set -euo pipefail
cd "$(dirname "$0")/.."
stages="${STANDCAL_TEST_STAGES:-normal fuzz sanitized}"
for s in $stages; do
  case "$s" in normal|fuzz|sanitized) ;; *) echo "test.sh: unknown stage '$s' (normal, fuzz, sanitized)" >&2; exit 2 ;; esac
done
summary=()
run_stage() {
  local name="$1"; shift
  local t0=$SECONDS
  echo "=== test.sh: stage $name ==="
  "$@"
  summary+=("$name: $((SECONDS - t0)) s")
  echo "=== test.sh: stage $name passed in $((SECONDS - t0)) s ==="
}
normal_labels=()
[[ " $stages " == *" sanitized "* ]] && normal_labels=(-LE '^short$')
normal() { bash scripts/build.sh && (cd build && ctest --output-on-failure -j"$(nproc)" "${normal_labels[@]}" "$@"); }
for s in $stages; do
  case "$s" in
    normal) run_stage normal normal "$@" ;;
    fuzz) run_stage fuzz bash scripts/fuzz.sh "${STANDCAL_FUZZ_SECONDS:-30}" ;;
    sanitized) run_stage sanitized bash scripts/test-sanitized.sh "$@" ;;
  esac
done
printf 'test.sh: all stages passed (%s)\n' "$(IFS=';'; echo "${summary[*]}")"
