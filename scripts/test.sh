#!/usr/bin/env bash
# The one test command (README, CI's .ci/run): installs dependencies, then runs
# three stages, each of which must pass:
#   normal     build (./build) and the whole ctest suite
#   fuzz       the libFuzzer targets, each for STANDCAL_FUZZ_SECONDS
#              (default 30) as ctest tests, in ./build-fuzz (scripts/fuzz.sh)
#   sanitized  the suite's short cases under ASan+UBSan, in the same
#              ./build-fuzz (clang; scripts/test-sanitized.sh)
# Every case runs once: with the sanitized stage selected, the normal stage
# runs the cases not labelled "short" (the [long] ones, the "normal-only"
# short cases of the run loop and the e2e runs, and any test outside the
# labels), the sanitized stage the short ones; without it, the normal stage
# runs them all.
# While the normal stage runs its cases (many of them wait on a simulated
# stand), the instrumented tree of the later stages is built in the
# background at the idle scheduling class (chrt --idle: it gets only CPU time
# nothing else wants, so the cases' timing is not disturbed); the fuzz and
# sanitized stages then find it built. Its log: build-fuzz.log.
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
fuzz_seconds="${STANDCAL_FUZZ_SECONDS:-30}"
background_pid=""
background_build() {
  [[ " $stages " == *" fuzz "* || " $stages " == *" sanitized "* ]] || return 0
  command -v chrt >/dev/null || return 0
  local targets=()
  [[ " $stages " == *" fuzz "* ]] && targets+=(fuzz_block_frame fuzz_register_decode fuzz_config fuzz_control_request
                                               fuzz_calibration fuzz_device_description fuzz_command_reply fuzz_stream_parser)
  [[ " $stages " == *" sanitized "* ]] && targets+=(sanitized_tests)
  setsid chrt --idle 0 bash scripts/sanitized-build.sh -DSTANDCAL_FUZZ_SECONDS="$fuzz_seconds" -- "${targets[@]}" \
    >build-fuzz.log 2>&1 &
  background_pid=$!
  # setsid: its own process group, so a failing normal stage stops all of it.
  trap '[ -z "$background_pid" ] || kill -- -"$background_pid" 2>/dev/null || true' EXIT
}
wait_background() {
  [ -n "$background_pid" ] || return 0
  local t0=$SECONDS
  if wait "$background_pid"; then
    echo "test.sh: the instrumented tree was built in the background (waited $((SECONDS - t0)) s more for it)"
  else
    # The later stages build again and show the error in their own output.
    echo "test.sh: the background build of the instrumented tree failed (build-fuzz.log); the next stage retries it"
  fi
  background_pid=""
}
normal() {
  bash scripts/build.sh
  background_build
  local rc=0
  (cd build && ctest --output-on-failure -j"$(nproc)" "${normal_labels[@]}" "$@") || rc=$?
  [ "$rc" -eq 0 ] || return "$rc"
  wait_background
}
for s in $stages; do
  case "$s" in
    normal) run_stage normal normal "$@" ;;
    fuzz) run_stage fuzz bash scripts/fuzz.sh "$fuzz_seconds" ;;
    sanitized) run_stage sanitized bash scripts/test-sanitized.sh "$@" ;;
  esac
done
printf 'test.sh: all stages passed (%s)\n' "$(IFS=';'; echo "${summary[*]}")"
