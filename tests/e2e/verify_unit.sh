#!/usr/bin/env bash
# systemd-analyze verify on the unit, with ExecStart pointing at the built binary.
#   verify_unit.sh UNIT BINARY [INSTANCE]   (INSTANCE: a template unit, verified as UNIT-NAME@INSTANCE)
set -euo pipefail
# Without systemd-analyze (Debian package systemd) the test is a reported
# skip: exit 77, SKIP_RETURN_CODE of its ctest registration.
command -v systemd-analyze >/dev/null || { echo "SKIPPED: systemd-analyze not found (apt-get install systemd)" >&2; exit 77; }
unit_src="$1"; binary="$2"; instance="${3:-}"; work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
name="$(basename "$unit_src")"
if [ -n "$instance" ]; then
  case "$name" in *@.service) ;; *) echo "verify_unit.sh: $name is not a template unit" >&2; exit 1 ;; esac
  name="${name%@.service}@${instance}.service"
  # The template's specifiers must have been expanded for this instance.
  grep -q '%i' "$unit_src" || { echo "verify_unit.sh: $unit_src uses no %i" >&2; exit 1; }
fi
sed "s|^ExecStart=[^ ]*|ExecStart=${binary}|" "$unit_src" > "$work/$name"
systemd-analyze verify "$work/$name"
