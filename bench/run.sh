#!/usr/bin/env bash
# Work-precision benchmark of issue #6: builds, runs bench/work_precision on the
# example scenes (a few minutes on 2 cores; --quick stops at M = 10^4), writes
# docs/performance.md and out/data/work_precision.dat, and draws
# out/figures/work_precision.png with gnuplot if it is installed.
#
# usage: bench/run.sh [BUILD_DIR] [--quick]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
shift || true
cd "$root"
cmake -S . -B "$build" >/dev/null
cmake --build "$build" -j2 --target work_precision >/dev/null
mkdir -p out/data out/figures docs
"$build/bench/work_precision" --scenes examples/scenes --out docs/performance.md \
    --data out/data/work_precision.dat "$@"
if command -v gnuplot >/dev/null; then
    gnuplot plots/work_precision.gp
fi
# Profile of the CVODE route (200 cold solves of parabolic_hole at P = 0.3),
# appended to the report.
if command -v perf >/dev/null; then
    tmp=$(mktemp -d)
    if perf record -q -o "$tmp/perf.data" -F 2000 -g \
        "$build/bench/work_precision" --scenes examples/scenes --profile-loop 200 2>/dev/null; then
        {
            echo "## Profile of the CVODE route"
            echo
            echo "\`perf record -F 2000 -g build/bench/work_precision --profile-loop 200\` (200 cold"
            echo "solves of parabolic_hole at P = 0.3), self time by shared object and by symbol:"
            echo
            echo '```'
            perf report -i "$tmp/perf.data" --no-children --stdio --sort dso -g none 2>/dev/null |
                grep -E '^ +[0-9]'
            echo
            perf report -i "$tmp/perf.data" --no-children --stdio --sort dso,sym -g none 2>/dev/null |
                grep -E '^ +[0-9]' | head -20
            echo '```'
        } >>docs/performance.md
    fi
    rm -rf "$tmp"
fi
