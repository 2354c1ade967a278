#!/usr/bin/env bash
# valgrind memcheck on the CLI: a sweep (the solver's whole life cycle) and
# error paths (bad scene value, bad --set, missing data file, failed output)
# must report no memory error and no definite or indirect leak.
#
# usage: valgrind.sh CANOPY_BINARY REPO_ROOT
# Exits 77 (ctest: skipped) when valgrind is not installed.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 CANOPY_BINARY REPO_ROOT" >&2
    exit 2
fi
canopy=$1
root=$2
if ! command -v valgrind >/dev/null 2>&1; then
    echo "skip  valgrind is not installed (apt-get install valgrind)"
    exit 77
fi
passed=0
failed=0
work=$(mktemp -d "${TMPDIR:-/tmp}/canopy_valgrind.XXXXXX") || exit 2
trap 'rm -rf "$work"' EXIT

# memcheck NAME EXPECTED_STATUS ARGS...: canopy ARGS under memcheck exits
# with EXPECTED_STATUS (memcheck's own failure status is 99).
memcheck() {
    local name=$1 expect=$2 rc
    shift 2
    valgrind -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite,indirect \
        --log-file="$work/$name.log" "$canopy" "$@" >/dev/null 2>"$work/$name.err"
    rc=$?
    if [ "$rc" -eq 99 ] || [ -s "$work/$name.log" ]; then
        failed=$((failed + 1))
        echo "FAIL  $name: memcheck reported errors:"
        sed 's/^/      /' "$work/$name.log"
    elif [ "$rc" -ne "$expect" ]; then
        failed=$((failed + 1))
        echo "FAIL  $name: exit status $rc, expected $expect: $(cat "$work/$name.err")"
    else
        passed=$((passed + 1))
        echo "ok    $name"
    fi
}

scene=$root/examples/scenes/parabolic_hole.ini
memcheck sweep_should_be_clean 0 sweep "$scene" --loads 0.2:1:5 --quiet
printf '[shape]\ntype = parabola\na = -1.9\nb = 2.9\nc = 2\nheight = 2\n[cords]\nlength = 1.5\n' \
    >"$work/short_cords.ini"
memcheck invalid_scene_should_be_clean 2 solve "$work/short_cords.ini"
memcheck bad_set_should_be_clean 2 solve "$scene" --set material.nu=1.5 --json
memcheck missing_table_should_be_clean 2 solve "$scene" --set shape.type=table \
    --set shape.file="$work/none.dat"
memcheck missing_scene_should_be_clean 2 sweep "$work/none.ini" --loads 0.2:1:5
memcheck unwritable_output_should_be_clean 4 sweep "$scene" --loads 0.2:0.2:1 \
    --out /nonexistent/dir/sweep.dat --quiet

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
