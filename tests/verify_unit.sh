#!/usr/bin/env bash
# systemd-analyze verify on the unit, with ExecStart pointing at the built binary.
set -euo pipefail
unit_src="$1"; binary="$2"; work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
sed "s|^ExecStart=[^ ]*|ExecStart=${binary}|" "$unit_src" > "$work/standcal.service"
systemd-analyze verify "$work/standcal.service"
