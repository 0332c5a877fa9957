#!/usr/bin/env bash
# Installs every Debian 12 package standcal needs to build, test and run.
# Safe to run twice: apt-get skips what is already installed.
set -euo pipefail
PKGS=(build-essential cmake pkg-config git
      libeigen3-dev coinor-libclp-dev coinor-libipopt-dev coinor-libcbc-dev
      libmodbus-dev libserialport-dev libspdlog-dev libfmt-dev libyaml-cpp-dev nlohmann-json3-dev libcli11-dev
      catch2 libsqlite3-dev sqlite3 libsystemd-dev
      socat mbpoll dpkg-dev systemd
      clang libclang-rt-14-dev)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${missing[@]}"
fi
