#!/usr/bin/env bash
# The long local fuzz run recorded in docs/reliability.md: one target, plain
# single-process libFuzzer, a fixed number of executions (default 10 million).
#
#   fuzz/long-run.sh <target> [runs]      e.g. fuzz/long-run.sh fuzz_config
#
# Needs the targets built (scripts/fuzz.sh 0 builds them and runs nothing long).
# Writes build-fuzz/long/<target>.log, keeps the grown corpus in
# build-fuzz/long/<target>/ and any crash/leak/timeout reproducer in
# build-fuzz/long/<target>-artifacts/, and prints the docs table row at the end.
# Exit status: libFuzzer's (0 = no crash).
set -uo pipefail
cd "$(dirname "$0")/.."
root="$PWD"
t="${1:?usage: fuzz/long-run.sh <target> [runs]}"
runs="${2:-10000000}"
bin="$root/build-fuzz/bin/$t"
[ -x "$bin" ] || { echo "$bin not built; run scripts/fuzz.sh 0 first" >&2; exit 2; }
extra=()
case "$t" in
  fuzz_config) extra=(-dict="$root/fuzz/dict/yaml.dict" -max_len=2048) ;;
  fuzz_control_request) extra=(-dict="$root/fuzz/dict/json.dict" -max_len=5000) ;;
  fuzz_device_description) extra=(-dict="$root/fuzz/dict/description.dict" -max_len=4096) ;;
  fuzz_command_reply) extra=(-dict="$root/fuzz/dict/reply.dict") ;;
esac
out="$root/build-fuzz/long"
mkdir -p "$out/$t" "$out/$t-artifacts"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:detect_stack_use_after_return=1:strict_string_checks=1"
# yaml-cpp allocates for every node: recording 30 frames per allocation was the
# largest cost of fuzz_config under ASan. 2 frames keep every check (a report
# still has the full stack of the bad access) and speed it up by about a fifth.
[ "$t" = fuzz_config ] && ASAN_OPTIONS="$ASAN_OPTIONS:malloc_context_size=2"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp"
cmd=("$bin" -runs="$runs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
     -artifact_prefix="$out/$t-artifacts/" "${extra[@]}" "$out/$t" "$root/fuzz/corpus/$t")
start=$(date +%s)
"${cmd[@]}" >"$out/$t.log" 2>&1
rc=$?
secs=$(( $(date +%s) - start ))
execs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$out/$t.log" | awk '{print $2}')
# Failures are crash-/leak-/timeout-/oom- files. libFuzzer also writes a
# slow-unit- file for its slowest input when that took > 10 s, which is not a
# failure (e.g. the process was paused) and is counted apart.
crashes=$(find "$out/$t-artifacts" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l)
slow=$(find "$out/$t-artifacts" -type f -name 'slow-unit-*' | wc -l)
[ "$slow" -gt 0 ] && echo "note: $slow slow-unit file(s) in $out/$t-artifacts (not failures; replay with $bin <file>)" >>"$out/$t.log"
files=$(find "$out/$t" -type f | wc -l)
bytes=$(du -sb "$out/$t" | awk '{print $1}')
echo "rc=$rc seconds=$secs" >>"$out/$t.log"
printf '| %s | %s | %d min %02d s | %s | %s files, %s KiB | `fuzz/long-run.sh %s %s` |\n' \
  "$t" "${execs:-?}" $((secs / 60)) $((secs % 60)) "$crashes (rc=$rc)" "$files" $((bytes / 1024)) "$t" "$runs" \
  | tee -a "$out/rows.md"
exit $rc
