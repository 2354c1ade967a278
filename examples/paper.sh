#!/usr/bin/env bash
# The paper's figures from one command: installs the Debian packages that are
# missing (.ci/deps.sh), configures and builds canopy in build/, then runs
# plots/paper.sh, which writes out/data/*.dat and out/figures/fig03.png ...
# fig14.png under the repository root.
#
#   bash examples/paper.sh            # PNG
#   FORMAT=svg bash examples/paper.sh # SVG (or pdf); FAST=1 for coarse sweeps
#
# Takes a few minutes on two cores; progress goes to standard error.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/.ci/deps.sh"
cmake -S "$root" -B "$root/build" >/dev/null
cmake --build "$root/build" --target canopy_cli -j2
exec bash "$root/plots/paper.sh" "$root/build/canopy" "$root/out"
