#!/usr/bin/env bash
# Work-precision benchmark of issue #6: builds, runs bench/work_precision on the
# example scenes (a few minutes on 2 cores; --quick stops at M = 10^4), writes
# docs/performance.md and out/data/work_precision.dat, and draws
# out/figures/work_precision.png with gnuplot if it is installed. Last, the
# random-scene benchmark (bench/random_scenes, 500 seeds, 100 with --quick;
# at the default tolerances and at rtol 1e-5; and 300 scenes of the flat
# family, 100 with --quick) rewrites the section "Random scenes" of
# docs/hard_cases.md.
#
# In between (issue #13): canopy against scipy's solve_bvp
# (bench/peers/solve_bvp.py, run with /usr/bin/python3 if it has scipy,
# otherwise skipped with a note) on parabolic_hole, cold at P = 0.01, 0.1,
# 0.4, 1 and the 20-load sweep; bench/peers/compare.py appends the section
# "canopy against scipy solve_bvp" to docs/performance.md and writes
# out/data/work_precision_peer.dat (second panel of the figure). With
# --sundials PREFIX (a SUNDIALS built by .ci/sundials-source.sh PREFIX),
# canopy is built a second time in build-sundials-opt against it: the
# summary against solve_bvp gives that build's ratios too, and a table
# compares both builds (100-load sweep, cold P = 0.01 and 1).
#
# usage: bench/run.sh [BUILD_DIR] [--quick] [--sundials PREFIX]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
shift || true
cd "$root"
# --sundials PREFIX is ours; the rest goes to work_precision.
sundials=""
wp_args=()
quick=0
while [ $# -gt 0 ]; do
    case $1 in
    --sundials)
        sundials=$(cd "$2" && pwd)
        shift 2
        ;;
    *)
        [ "$1" = --quick ] && quick=1
        wp_args+=("$1")
        shift
        ;;
    esac
done
cmake -S . -B "$build" >/dev/null
cmake --build "$build" -j2 --target work_precision >/dev/null
mkdir -p out/data out/figures docs
"$build/bench/work_precision" --scenes examples/scenes --out docs/performance.md \
    --data out/data/work_precision.dat ${wp_args[@]+"${wp_args[@]}"}

# With --sundials: canopy built a second time, against that SUNDIALS.
if [ -n "$sundials" ]; then
    echo "==  canopy against the SUNDIALS in $sundials (build-sundials-opt)" >&2
    cmake -S . -B build-sundials-opt -DCMAKE_PREFIX_PATH="$sundials" \
        -DCMAKE_BUILD_TYPE="$(sed -n 's/^CMAKE_BUILD_TYPE:[A-Z]*=//p' "$build/CMakeCache.txt")" \
        >/dev/null
    cmake --build build-sundials-opt -j2 --target work_precision >/dev/null
fi

# canopy against scipy's solve_bvp (issue #13 goal 3), and with --sundials
# the same peer runs against canopy's second build.
rm -f out/data/work_precision_peer.dat
"$build/bench/work_precision" --scenes examples/scenes --cases out/data/cases_canopy.dat
second=()
if [ -n "$sundials" ]; then
    build-sundials-opt/bench/work_precision --scenes examples/scenes \
        --cases out/data/cases_canopy_opt.dat
    second=(--second out/data/cases_canopy_opt.dat --second-label "Release SUNDIALS")
fi
if /usr/bin/python3 -c 'import scipy.integrate' 2>/dev/null; then
    echo "== canopy against solve_bvp" >&2
    peer_tols=1e-3,1e-4,1e-5,1e-6,1e-7,1e-8
    [ "$quick" = 1 ] && peer_tols=1e-3,1e-5,1e-7
    /usr/bin/python3 bench/peers/solve_bvp.py examples/scenes/parabolic_hole.ini \
        --tols "$peer_tols" >out/data/cases_solve_bvp.dat 2>out/data/cases_solve_bvp.log
    /usr/bin/python3 bench/peers/compare.py out/data/cases_canopy.dat \
        out/data/cases_solve_bvp.dat --md out/data/solve_bvp.md \
        --data out/data/work_precision_peer.dat ${second[@]+"${second[@]}"}
    cat out/data/solve_bvp.md >>docs/performance.md
else
    echo "solve_bvp peer skipped: /usr/bin/python3 with scipy not found" >&2
    printf '## canopy against scipy solve_bvp\n\nNot measured in this run: %s\n\n' \
        "/usr/bin/python3 with scipy not found (Debian: apt-get install python3-scipy)." \
        >>docs/performance.md
fi

# Debian's SUNDIALS against an optimised build of the same source (issue #13 goal 5).
{
    echo "## Two SUNDIALS builds"
    echo
    if [ -n "$sundials" ]; then
        "$build/bench/work_precision" --scenes examples/scenes --build-times >out/data/times_debian.txt
        build-sundials-opt/bench/work_precision --scenes examples/scenes --build-times \
            >out/data/times_opt.txt
        echo "Debian's packaged SUNDIALS 6.4.1 (built without optimisation: its debian/rules"
        echo "passes -DCMAKE_C_FLAGS=-fcommon, which replaces dpkg's -O2) against the same source"
        echo "(\`apt-get source sundials\`) built with -DCMAKE_BUILD_TYPE=Release by"
        echo "\`.ci/sundials-source.sh PREFIX\`; canopy itself is the same build type in both"
        echo "(\`bench/run.sh --sundials PREFIX\`). Default settings, parabolic_hole, CPU seconds"
        echo "(sweep: median of 5; cold: median of repeated cold solves)."
        echo
        echo "| run | Debian SUNDIALS s | Release SUNDIALS s | speed-up |"
        echo "|---|---|---|---|"
        join <(sort out/data/times_debian.txt) <(sort out/data/times_opt.txt) |
            awk '{ name = $1 == "sweep100" ? "100-load sweep 0.05 ... 2.5" : \
                   $1 == "cold0.01" ? "cold solve P = 0.01" : "cold solve P = 1";
                   printf "| %s | %.3g | %.3g | %.2f |\n", name, $2, $4, $2 / $4 }'
    else
        echo "Not measured in this run: \`.ci/sundials-source.sh PREFIX\` builds CVODE and"
        echo "KINSOL from Debian's source package with optimisation, and"
        echo "\`bench/run.sh --sundials PREFIX\` compares both builds here."
    fi
    echo
} >>docs/performance.md

# The numbers behind each goal of issue #13 (bench/goals.py).
cmake --build "$build" -j2 --target canopy_cli >/dev/null
peer_md=out/data/solve_bvp.md
[ -s out/data/work_precision_peer.dat ] || peer_md=
python3 bench/goals.py "$build/canopy" out/data/cases_canopy.dat --report docs/performance.md \
    ${peer_md:+--peer "$peer_md"} >out/data/goals.md
cat out/data/goals.md >>docs/performance.md
# what would close the goals still missed (hand-written)
{ cat bench/goals_notes.md; echo; } >>docs/performance.md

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
                grep -E '^ +[0-9]' | sed -n '1,20p' # not head: with pipefail its SIGPIPE would end the script
            echo '```'
        } >>docs/performance.md
    fi
    rm -rf "$tmp"
fi

# Random scenes (tests/random_scene.c): cold solves of seeded random scenes,
# each checked a posteriori with canopy_verify; 500 seeds (100 with --quick).
# The result replaces the section between the random-scenes markers of
# docs/hard_cases.md (not performance.md: it is about robustness, not speed).
# The same seeds at rtol 1e-5 (the cold start at loose tolerances, solver.c:
# cold_start) replace the section between the random-scenes-loose markers.
nrandom=500
if [ "$quick" = 1 ]; then nrandom=100; fi
cmake --build "$build" -j2 --target random_scenes >/dev/null
splice() { # splice MARKER BODY: replaces the lines between the MARKER comments
    awk -v body="$2" -v begin="<!-- $1:begin -->" -v end="<!-- $1:end -->" '
        $0 == begin { print; while ((getline line < body) > 0) print line; skip = 1; next }
        $0 == end { skip = 0 }
        !skip' docs/hard_cases.md >docs/hard_cases.md.tmp
    mv docs/hard_cases.md.tmp docs/hard_cases.md
}
"$build/bench/random_scenes" "$nrandom" --data tests/data --quiet \
    --markdown out/data/random_scenes.md >out/data/random_scenes.txt
splice random-scenes out/data/random_scenes.md
"$build/bench/random_scenes" "$nrandom" --rtol 1e-5 --data tests/data --quiet \
    --markdown out/data/random_scenes_loose.md >out/data/random_scenes_loose.txt
splice random-scenes-loose out/data/random_scenes_loose.md
# The flat family (flat, conical and extended-skirt canopies): 300 seeds
# (100 with --quick).
nflat=300
if [ "$quick" = 1 ]; then nflat=100; fi
"$build/bench/random_scenes" "$nflat" --flat --data tests/data --quiet \
    --markdown out/data/random_scenes_flat.md >out/data/random_scenes_flat.txt
splice random-scenes-flat out/data/random_scenes_flat.md
