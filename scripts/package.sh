#!/usr/bin/env bash
# Builds standcal (./build, scripts/build.sh) and the Debian package
# build/standcal_<version>_<arch>.deb (cmake/Packaging.cmake). Install it on a
# lab PC with `apt-get install ./build/standcal_<version>_<arch>.deb`
# (docs/daemon.md, "Installing").
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
(cd build && cpack -G DEB >/dev/null)
ls -1 "$PWD"/build/standcal_*.deb
