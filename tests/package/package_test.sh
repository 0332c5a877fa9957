#!/usr/bin/env bash
# The Debian package, built from this build directory and installed into a
# fresh root with dpkg (maintainer scripts run with DPKG_ROOT, as
# `dpkg --root ... --force-script-chrootless` runs them):
#   package_test.sh BUILD_DIR SOURCE_DIR
# Checks the package's files, conffile and dependencies; after install, the
# standcal user and group, the data directory owned by them, a working
# binary, the installed units (ExecStart at /usr/bin, systemd-analyze verify,
# exposure "OK"); after removal and purge, the data directory and a run in it
# still there. Exit 77 (ctest: skipped) without root, cpack or dpkg.
set -euo pipefail
build="$1"; src="$2"
for tool in cpack dpkg dpkg-deb dpkg-shlibdeps systemd-analyze; do
  command -v "$tool" >/dev/null || { echo "SKIP: $tool is not installed"; exit 77; }
done
[ "$(id -u)" = 0 ] || { echo "SKIP: dpkg --root needs root here"; exit 77; }
work="$(mktemp -d)"; trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

(cd "$build" && cpack -G DEB -B "$work/out" >"$work/cpack.log" 2>&1) || { cat "$work/cpack.log"; fail "cpack -G DEB failed"; }
debs=("$work"/out/standcal_*_*.deb)
[ ${#debs[@]} = 1 ] && [ -f "${debs[0]}" ] || fail "no single standcal_<version>_<arch>.deb in $work/out"
deb="${debs[0]}"
version="$(dpkg-deb -f "$deb" Version)"; arch="$(dpkg-deb -f "$deb" Architecture)"
[ "$(basename "$deb")" = "standcal_${version}_${arch}.deb" ] || fail "file name $(basename "$deb")"
grep -qx "project(standcal VERSION ${version} LANGUAGES C CXX)" "$src/CMakeLists.txt" || fail "version $version is not the project's"

contents="$(dpkg-deb -c "$deb" | awk '{print $6}')"
for f in ./usr/bin/standcal ./usr/bin/standsim ./usr/lib/systemd/system/standcal.service \
         ./usr/lib/systemd/system/standcal@.service ./usr/lib/sysusers.d/standcal.conf \
         ./usr/lib/tmpfiles.d/standcal.conf ./etc/standcal/standcal.yaml \
         ./usr/share/doc/standcal/README.md ./usr/share/doc/standcal/daemon.md \
         ./usr/share/doc/standcal/calibration.md ./usr/share/standcal/examples/demo.yaml \
         ./usr/share/standcal/examples/devices/turntable-scpi-decimal.yaml; do
  grep -qxF "$f" <<<"$contents" || fail "$f is not in the package"
done
! grep -q '^\./usr/local/' <<<"$contents" || fail "files under /usr/local"
! grep -q 'test_\|bench_' <<<"$contents" || fail "test or bench binaries in the package"
dpkg-deb --ctrl-tarfile "$deb" | tar -xO ./conffiles | grep -qx /etc/standcal/standcal.yaml ||
  fail "/etc/standcal/standcal.yaml is not a conffile"
depends="$(dpkg-deb -f "$deb" Depends)"
for lib in libmodbus5 libserialport0 libyaml-cpp0.7 libsqlite3-0 libsystemd0 coinor-libipopt1v5 coinor-libcbc3 adduser; do
  grep -q "\b$lib\b" <<<"$depends" || fail "Depends lacks $lib: $depends"
done

# A fresh root: an empty dpkg database and nothing else.
root="$work/root"
mkdir -p "$root"/var/lib/dpkg/{info,updates,triggers}
touch "$root"/var/lib/dpkg/{status,available}
dpkgr() { dpkg --root="$root" --force-script-chrootless --force-depends --log=/dev/null "$@"; }
dpkgr -i "$deb" >"$work/install.log" 2>&1 || { cat "$work/install.log"; fail "dpkg -i failed"; }
dpkg --root="$root" -s standcal | grep -qx 'Status: install ok installed' || fail "not installed ok"
user_line="$(grep '^standcal:' "$root/etc/passwd")" || fail "no standcal user in the root's /etc/passwd"
grep -q '^standcal:' "$root/etc/group" || fail "no standcal group"
uid="$(cut -d: -f3 <<<"$user_line")"; gid="$(cut -d: -f4 <<<"$user_line")"
[ "$uid" -lt 1000 ] || fail "standcal is not a system user (uid $uid)"
[ "$(cut -d: -f7 <<<"$user_line")" = /usr/sbin/nologin ] || fail "standcal has a login shell"
for d in var/lib/standcal var/lib/standcal/runs; do
  [ -d "$root/$d" ] || fail "/$d was not created"
  [ "$(stat -c '%u:%g %a' "$root/$d")" = "$uid:$gid 750" ] || fail "/$d is $(stat -c '%u:%g %a' "$root/$d")"
done
[ -f "$root/etc/standcal/standcal.yaml" ] || fail "no /etc/standcal/standcal.yaml"
cmp -s "$root/etc/standcal/standcal.yaml" "$src/config/standcal.example.yaml" || fail "the conffile is not the example"
"$root/usr/bin/standcal" --version | grep -qx "standcal $version" || fail "the installed standcal does not run"
for unit in standcal.service standcal@.service; do
  grep -q '^ExecStart=/usr/bin/standcal daemon ' "$root/usr/lib/systemd/system/$unit" || fail "$unit ExecStart"
done
"$src/tests/e2e/verify_unit.sh" "$root/usr/lib/systemd/system/standcal.service" "$root/usr/bin/standcal" ||
  fail "systemd-analyze verify on the installed standcal.service"
"$src/tests/e2e/verify_unit.sh" "$root/usr/lib/systemd/system/standcal@.service" "$root/usr/bin/standcal" bench1 ||
  fail "systemd-analyze verify on the installed standcal@bench1.service"
exposure="$(cd "$work" && systemd-analyze security --offline=yes --root="$root" standcal.service 2>&1 | tail -1)"
grep -q 'Overall exposure level for standcal.service: [0-9.]* OK' <<<"$exposure" || fail "exposure: $exposure"

# A run's data in the data directory, then removal and purge.
mkdir -p "$root/var/lib/standcal/runs/20261216T000000Z-1"
echo "measured" >"$root/var/lib/standcal/runs/20261216T000000Z-1/run.sqlite"
dpkgr -r standcal >"$work/remove.log" 2>&1 || { cat "$work/remove.log"; fail "dpkg -r failed"; }
[ ! -e "$root/usr/bin/standcal" ] || fail "standcal still installed after removal"
[ -f "$root/etc/standcal/standcal.yaml" ] || fail "removal deleted the conffile"
dpkgr -P standcal >"$work/purge.log" 2>&1 || { cat "$work/purge.log"; fail "dpkg -P failed"; }
[ ! -e "$root/etc/standcal/standcal.yaml" ] || fail "purge kept the conffile"
grep -qx measured "$root/var/lib/standcal/runs/20261216T000000Z-1/run.sqlite" || fail "removal lost the data directory"
echo "package: $(basename "$deb") ($(stat -c %s "$deb") bytes) installs, runs and is removed; the data directory stays"
