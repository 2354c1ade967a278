#!/usr/bin/env bash
# Tests of `canopy critical` (issue #3) and of how a sweep reports failed
# loads: the critical load of the ideal parabolic canopy in text and JSON,
# usage and input errors, a solve failure (exit 3), and a sweep in which
# some loads fail while the others are still written.
#
# usage: test_critical.sh CANOPY_BINARY REPO_ROOT
# Prints one line per test and a final "N passed, M failed"; exits 1 if any
# test failed.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 CANOPY_BINARY REPO_ROOT" >&2
    exit 2
fi
canopy=$1
root=$2
scene="$root/examples/scenes/parabolic_hole.ini"

# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
cli_setup critical



# expect_status NAME STATUS TEXT ARGS...: exits STATUS, stderr mentions TEXT.
expect_status() {
    local name=$1 status=$2 text=$3
    shift 3
    run "$@"
    if [ "$rc" -ne "$status" ]; then
        fail "$name" "exit status $rc, expected $status (stderr: $err)"
    elif [ "${err#*"$text"}" = "$err" ]; then
        fail "$name" "stderr does not mention '$text': $err"
    else
        pass "$name"
    fi
}

# ---- usage and input errors ----------------------------------------------------
expect_status critical_without_scene_should_exit_1 1 "SCENE" critical
expect_status critical_with_three_field_loads_should_exit_1 1 "FROM:TO" \
    critical "$scene" --loads 1:2:3
expect_status critical_with_reversed_loads_should_exit_1 1 "0 < FROM < TO" \
    critical "$scene" --loads 2:1
expect_status critical_with_text_loads_should_exit_1 1 "finite" critical "$scene" --loads a:2
expect_status critical_with_an_option_of_another_command_should_exit_1 1 "--out" \
    critical "$scene" --out x
expect_status critical_with_a_bad_set_should_exit_2 2 "material.N_cr" \
    critical "$scene" --set material.N_cr=abc

# ---- the critical load of the ideal parabolic canopy ----------------------------
# formulation.md section 6: fully taut between P = 1.80 and 1.85.
run critical "$scene" --loads 1.5:2.2
rows=$(printf '%s\n' "$out" | grep -v '^#')
if [ "$rc" -eq 0 ] && [ "$(printf '%s\n' "$out" | head -1)" = "# P s event" ] &&
    [ "$(printf '%s\n' "$rows" | wc -l)" -eq 1 ] &&
    printf '%s\n' "$rows" | awk '{exit !($1 > 1.80 && $1 < 1.85 && $2 > 0 && $3 == "vanishes")}'; then
    pass critical_should_print_the_load_where_the_last_zone_vanishes
else
    fail critical_should_print_the_load_where_the_last_zone_vanishes "rc=$rc out=$out err=$err"
fi

run critical "$scene" --loads 1.5:2.2 --json
compact=$(printf '%s' "$out" | tr -d ' \n')
case $compact in
'{"status":"converged","critical_loads":[{"load":1.8'*',"s":'*',"event":"vanishes"}]}')
    pass critical_json_should_list_load_s_and_event ;;
*) fail critical_json_should_list_load_s_and_event "rc=$rc out=$out" ;;
esac

run critical "$scene" --loads 2.5:5 --json
compact=$(printf '%s' "$out" | tr -d ' \n')
if [ "$rc" -eq 0 ] && [ "$compact" = '{"status":"converged","critical_loads":[]}' ]; then
    pass critical_json_should_give_an_empty_list_for_a_taut_range
else
    fail critical_json_should_give_an_empty_list_for_a_taut_range "rc=$rc out=$out"
fi

# ---- failures --------------------------------------------------------------------
# One Newton iteration and one continuation step cannot converge from a cold
# start: every solve fails.
run critical "$scene" --loads 1.5:2.2 --set solver.max_iterations=1 --set solver.max_cont_steps=1 --json
if [ "$rc" -eq 3 ] && [ "${err#canopy: }" != "$err" ] &&
    [ "${out#*\"status\": \"noconv\"}" != "$out" ] && [ "${out#*\"message\"}" != "$out" ]; then
    pass critical_with_failing_solves_should_exit_3_with_status_and_message
else
    fail critical_with_failing_solves_should_exit_3_with_status_and_message "rc=$rc out=$out err=$err"
fi

# With at most one zone interface per shot every wrinkled load fails (event
# chattering; one segment per shot), the taut ones (P above 1.85) converge: the sweep must keep
# their rows, name the failed load on stderr and in the table, and exit 3.
run sweep "$scene" --loads 1:3:3 --set solver.max_events=1 --set solver.method=single --quiet
data=$(printf '%s\n' "$out" | grep -v '^#' | awk '{print $1}' | tr '\n' ' ')
if [ "$rc" -eq 3 ] && [ "$data" = "2 3 " ] &&
    [ "${out#*"# failed P=1 "}" != "$out" ] && [ "${err#*"load P=1 failed"}" != "$err" ] &&
    [ "${err#*"chattering"}" != "$err" ]; then
    pass sweep_should_keep_converged_rows_and_exit_3_when_some_loads_fail
else
    fail sweep_should_keep_converged_rows_and_exit_3_when_some_loads_fail "rc=$rc data=$data err=$err"
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
