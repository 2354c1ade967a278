#!/usr/bin/env bash
# Work-precision benchmark of issue #6: builds, runs bench/work_precision on the
# example scenes (a few minutes on 2 cores; --quick stops at M = 10^4), writes
# docs/performance.md and out/data/work_precision.dat, and draws
# out/figures/work_precision.png with gnuplot if it is installed. Last, the
# random-scene benchmark (bench/random_scenes, 500 seeds, 100 with --quick)
# rewrites the section "Random scenes" of docs/hard_cases.md.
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

# Random scenes (tests/random_scene.c): cold solves of seeded random scenes,
# each checked a posteriori with canopy_verify; 500 seeds (100 with --quick).
# The result replaces the section between the random-scenes markers of
# docs/hard_cases.md (not performance.md: it is about robustness, not speed).
nrandom=500
for arg in "$@"; do
    if [ "$arg" = --quick ]; then nrandom=100; fi
done
cmake --build "$build" -j2 --target random_scenes >/dev/null
"$build/bench/random_scenes" "$nrandom" --data tests/data --quiet \
    --markdown out/data/random_scenes.md >out/data/random_scenes.txt
awk -v body=out/data/random_scenes.md '
    /<!-- random-scenes:begin -->/ { print; while ((getline line < body) > 0) print line; skip = 1; next }
    /<!-- random-scenes:end -->/ { skip = 0 }
    !skip' docs/hard_cases.md >docs/hard_cases.md.tmp
mv docs/hard_cases.md.tmp docs/hard_cases.md
