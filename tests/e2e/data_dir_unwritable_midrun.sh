#!/usr/bin/env bash
# The data directory becomes unwritable while a run is going on (its
# permissions are taken away, as a careless chmod or a provisioning script
# would): a non-root standcal keeps storing into the files it already has
# open (SQLite in WAL mode creates no new files per transaction), so no
# measured position is lost; the report cannot be created at the end and the
# run ends `failed` with that reason, exit 1. Once the permissions are back,
# `standcal report` writes the report from the store.
#
# Why permissions and not a read-only mount: a file system holding a file
# open for writing cannot be remounted read-only (EBUSY, also for a bind
# mount), so that case is only testable at start (fault campaign, row
# read-only). Root ignores permission bits, so as root the daemon runs as
# `nobody` (setpriv), as the service runs as its own user.
#
#   data_dir_unwritable_midrun.sh <standcal binary>
set -euo pipefail
standcal="$1"
work="$(mktemp -d /tmp/standcal-unwritable.XXXXXX)"
trap 'chmod -R u+w "$work" 2>/dev/null || true; rm -rf "$work"' EXIT
as_user=()
if [ "$(id -u)" -eq 0 ]; then
  command -v setpriv >/dev/null || { echo "setpriv missing"; exit 77; }
  as_user=(setpriv --reuid=65534 --regid=65534 --clear-groups)
  chmod 755 "$work"
  # The unprivileged user must reach the binaries: a build tree under a
  # directory it cannot search (e.g. a 0700 mktemp directory) is a missing
  # prerequisite, not a failure of the behaviour under test.
  "${as_user[@]}" test -x "$standcal" -a -x "$(dirname "$standcal")/standsim" ||
    { echo "SKIP: user nobody cannot reach $(dirname "$standcal") (a parent directory is not searchable)"; exit 77; }
fi
fail() { echo "FAIL: $*"; echo "--- log"; cat "$work/log" || true; exit 1; }

cat >"$work/config.yaml" <<'YAML'
grid: {alpha: [0, 360, 20], beta: [0, 360, 20]}
mounting: {Q: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}
bounds: {v_max: [0.005, 0.005, 0.005], u_max: {'12': 0.005, '13': 0.005, '23': 0.005}}
convention: A1
sigma: 1.0e-04  # loose enough for 4 s dwells at 100x: the run's only fault is the directory
plan: {joint: false}  # the per-target union: the test waits for position 10 of its 52
run: {settle_time_s: 1.0, settle_timeout_s: 60, dwell_s: 4.0, angle_read_interval_s: 0.2,
  max_attempts: 3, g_model: 9.81, order: nearest}
turntable: {deadband_deg: 0.002, retries: 2, response_timeout_s: 0.5}
checks: {accel_spread_max: 0.003, accel_trend_max: 2.0e-05, accel_mean_stability_max: 0.0003,
  min_samples: 200}
hardware:
  backend: simulated
  simulator: {seed: 7, time_scale: 100, modbus: {transport: tcp, port: 0}, gravity: {g_model: 9.81}}
YAML
mkdir "$work/data"
[ ${#as_user[@]} -gt 0 ] && chown 65534:65534 "$work/data"

"${as_user[@]}" "$standcal" run --config "$work/config.yaml" --data-dir "$work/data" >"$work/log" 2>&1 &
pid=$!
# Wait (bounded) until 10 positions are reported stored, then take write
# permission away from the data directory and the run directory.
for _ in $(seq 1 600); do
  grep -q '^\[ 10/52\]' "$work/log" 2>/dev/null && break
  kill -0 "$pid" 2>/dev/null || break
  sleep 0.1
done
grep -q '^\[ 10/52\]' "$work/log" || fail "the run did not reach position 10"
run_dir="$(find "$work/data" -mindepth 1 -maxdepth 1 -type d | head -1)"
chmod 0555 "$work/data" "$run_dir"
set +e
wait "$pid"
code=$?
set -e
chmod 0755 "$work/data" "$run_dir"

[ "$code" -eq 1 ] || fail "exit $code, expected 1 (run failed)"
grep -q 'cannot write the report: .*Permission denied' "$work/log" || fail "no reason naming the report and the error"
db="$run_dir/run.sqlite"
[ "$(sqlite3 "$db" 'PRAGMA integrity_check')" = ok ] || fail "integrity_check"
[ "$(sqlite3 "$db" 'SELECT state FROM run')" = failed ] || fail "store state is not failed"
sqlite3 "$db" 'SELECT failure_reason FROM run' | grep -q 'Permission denied' || fail "store reason"
# Every position the run printed as stored (printed only after its commit) is in the store.
printed=$(grep -c '^\[ *[0-9]*/52\].*attempt [0-9]*  ok' "$work/log" || true)
stored=$(sqlite3 "$db" "SELECT count(*) FROM measured_position")
[ "$printed" -eq 52 ] || fail "printed $printed positions as stored, expected all 52"
[ "$stored" -ge "$printed" ] || fail "store holds $stored positions, the run printed $printed"
# With write access back the report is written from the store.
"${as_user[@]}" "$standcal" report "$run_dir" >"$work/log-report" 2>&1 || { cat "$work/log-report"; fail "standcal report"; }
[ -s "$run_dir/report.yaml" ] || fail "no report.yaml after standcal report"
echo "ok: $stored positions kept, run failed with the reason, report rewritten"
