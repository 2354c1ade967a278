#!/usr/bin/env bash
# The whole test suite from a fresh checkout: installs what is missing,
# configures and builds in build/, runs ctest.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
bash "$root/.ci/deps.sh"
cmake -S "$root" -B "$root/build" -DCMAKE_BUILD_TYPE=RelWithDebInfo
cmake --build "$root/build" -j2
cd "$root/build" && ctest --output-on-failure -j2 "$@"
