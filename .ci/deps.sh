#!/usr/bin/env bash
# Installs canopy's build and test dependencies from Debian's packages when
# any is missing. Safe to run again; needs root (or sudo) only to install.
# valgrind: tests/valgrind.sh; clang + libclang-rt-14-dev: the libFuzzer
# target (tests/fuzz) that .ci/run builds.
set -euo pipefail
pkgs=(build-essential cmake pkg-config libsundials-dev check libinih-dev gnuplot-nox
    valgrind clang libclang-rt-14-dev)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0
echo "installing: ${missing[*]}" >&2
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
