#!/usr/bin/env bash
# Tests of the canopy command-line tool: usage errors, help and version,
# invalid scenes, and (when the example scene exists) a real solve, its JSON
# and profile output, and that a failed write leaves no file behind.
#
# usage: test_cli.sh CANOPY_BINARY REPO_ROOT
# Prints one line per test and a final "N passed, M failed"; exits 1 if any
# test failed.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 CANOPY_BINARY REPO_ROOT" >&2
    exit 2
fi
canopy=$1
root=$2

# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
cli_setup cli



# expect_error NAME STATUS TEXT ARGS...: canopy ARGS exits STATUS with exactly
# one stderr line starting "canopy: " and containing TEXT.
expect_error() {
    local name=$1 status=$2 text=$3
    shift 3
    run "$@"
    if [ "$rc" -ne "$status" ]; then
        fail "$name" "exit status $rc, expected $status (stderr: $err)"
    elif [ "$(printf '%s\n' "$err" | wc -l)" -ne 1 ] || [ "${err#canopy: }" = "$err" ]; then
        fail "$name" "stderr is not one 'canopy: ' line: $err"
    elif [ "${err#*"$text"}" = "$err" ]; then
        fail "$name" "stderr does not mention '$text': $err"
    else
        pass "$name"
    fi
}

# A small scene that reads but does not validate (no shape), for input errors
# that must be caught before any solve.
printf '[load]\nP = 0.4\n' >"$work/partial.ini"
printf '[load]\nP = 0.4\nbogus_key = 1\n' >"$work/unknown_key.ini"

# ---- usage ----------------------------------------------------------------
expect_error no_command_should_exit_1 1 "command"
expect_error unknown_command_should_exit_1_and_name_it 1 "frobnicate" frobnicate
expect_error unknown_top_level_option_should_exit_1 1 "--frob" --frob
expect_error unknown_option_should_exit_1_and_name_it 1 "--bogus" solve "$work/partial.ini" --bogus
expect_error option_of_another_command_should_exit_1 1 "--loads" solve "$work/partial.ini" --loads 1:2:3
expect_error missing_scene_should_exit_1 1 "SCENE" solve
expect_error second_scene_should_exit_1 1 "extra.ini" solve "$work/partial.ini" extra.ini
expect_error missing_option_argument_should_exit_1 1 "--profile" solve "$work/partial.ini" --profile
expect_error flag_with_value_should_exit_1 1 "--json" solve "$work/partial.ini" --json=yes
expect_error set_without_equals_should_exit_1 1 "load.P" solve "$work/partial.ini" --set load.P
expect_error sweep_without_loads_should_exit_1 1 "--loads" sweep "$work/partial.ini"
expect_error loads_with_two_fields_should_exit_1 1 "--loads '0.1:2' must be FROM:TO:N" \
    sweep "$work/partial.ini" --loads 0.1:2
expect_error loads_with_four_fields_should_exit_1 1 "1:2:3:4" sweep "$work/partial.ini" --loads 1:2:3:4
expect_error loads_with_text_should_exit_1 1 "a:2:3" sweep "$work/partial.ini" --loads a:2:3
expect_error loads_with_trailing_junk_should_exit_1 1 "0.1x:2:3" sweep "$work/partial.ini" --loads 0.1x:2:3
expect_error loads_with_infinity_should_exit_1 1 "1:inf:3" sweep "$work/partial.ini" --loads 1:inf:3
expect_error loads_from_zero_should_exit_1 1 "positive" sweep "$work/partial.ini" --loads 0:2:3
expect_error loads_with_zero_count_should_exit_1 1 "N must" sweep "$work/partial.ini" --loads 0.1:2:0
expect_error loads_with_fractional_count_should_exit_1 1 "N must" sweep "$work/partial.ini" --loads 0.1:2:2.5
expect_error reaction_without_pressures_should_exit_1 1 "--pressures" reaction "$work/partial.ini"
expect_error pressures_malformed_should_exit_1 1 "--pressures" reaction "$work/partial.ini" --pressures 1:2

# ---- help and version -------------------------------------------------------
run --version
version=$(sed -n 's/^#define CANOPY_VERSION "\(.*\)"$/\1/p' "$root/include/canopy.h")
if [ "$rc" -eq 0 ] && [ -n "$version" ] && [ "$out" = "canopy $version" ]; then
    pass version_should_print_canopy_and_the_header_version
else
    fail version_should_print_canopy_and_the_header_version "rc=$rc out=$out"
fi

run --help
missing=""
for word in solve sweep reaction --set --json --profile --quiet --loads --log --out \
    --pressures --version "exit status" "  0  " "  1  " "  2  " "  3  " "  4  " "  5  "; do
    case $out in *"$word"*) ;; *) missing="$missing '$word'" ;; esac
done
if [ "$rc" -eq 0 ] && [ -z "$missing" ] && [ -z "$err" ]; then
    pass help_should_list_every_command_option_and_exit_status
else
    fail help_should_list_every_command_option_and_exit_status "rc=$rc missing:$missing"
fi

run -h
if [ "$rc" -eq 0 ] && [ "${out#usage:}" != "$out" ]; then
    pass short_help_should_print_usage
else
    fail short_help_should_print_usage "rc=$rc"
fi

run sweep --help
if [ "$rc" -eq 0 ] && [ "${out#*--loads}" != "$out" ]; then
    pass command_help_should_describe_its_options
else
    fail command_help_should_describe_its_options "rc=$rc"
fi

# ---- invalid input ------------------------------------------------------------
expect_error missing_scene_file_should_exit_2 2 "no_such_scene.ini" solve "$work/no_such_scene.ini"
expect_error unknown_scene_key_should_exit_2_and_name_it 2 "bogus_key" solve "$work/unknown_key.ini"
expect_error bad_set_value_should_exit_2_and_name_the_key 2 "load.P" \
    solve "$work/partial.ini" --set load.P=abc
expect_error unknown_set_key_should_exit_2_and_name_it 2 "nosuch" \
    solve "$work/partial.ini" --set nosuch.key=1
run solve "$work/unknown_key.ini" --json
case $out in
*'"status"'*'"message"'*'bogus_key'*) pass invalid_scene_with_json_should_print_status_and_message ;;
*) fail invalid_scene_with_json_should_print_status_and_message "rc=$rc out=$out" ;;
esac

# ---- solving (needs the solver and the example scene) --------------------------
scene="$root/examples/scenes/parabolic_hole.ini"
if [ ! -f "$scene" ]; then
    for t in solve_json_should_report_converged profile_should_write_header_and_500_rows \
        profile_to_missing_directory_should_exit_4_and_leave_nothing \
        profile_over_a_directory_should_exit_4_and_leave_no_temporary \
        sweep_should_write_one_row_per_load; do
        skip "$t" "$scene does not exist"
    done
else
    cp "$scene" "$work/scene.ini"

    run solve "$work/scene.ini" --json
    if [ "$rc" -ne 0 ]; then
        fail solve_json_should_report_converged "exit status $rc: $err"
    elif command -v python3 >/dev/null 2>&1; then
        if printf '%s' "$out" | python3 -c '
import json, sys
r = json.load(sys.stdin)
keys = ["status", "load", "pressure", "lambda_theta0", "reaction", "wrinkle_zones",
        "wrinkle_fraction", "max_Ns", "max_Ntheta", "max_lambda_s", "max_lambda_theta",
        "top_height", "meridian_length", "newton_iterations", "rhs_evaluations", "ode_steps",
        "shots", "residual_norm", "cpu_seconds", "min_wrinkle_margin", "setup_seconds"]
missing = [k for k in keys if k not in r]
assert not missing, "missing keys %s" % missing
assert r["status"] == "converged", r["status"]
assert abs(r["load"] - 0.4) < 1e-12, r["load"]
' 2>"$work/py"; then
            pass solve_json_should_report_converged
        else
            fail solve_json_should_report_converged "$(tail -1 "$work/py")"
        fi
    else
        case $out in
        *'"status": "converged"'*) pass solve_json_should_report_converged ;;
        *) fail solve_json_should_report_converged "$out" ;;
        esac
    fi

    header='# s z r zbar rbar phibar N_s N_theta lambda_s lambda_theta wrinkled'
    run solve "$work/scene.ini" --quiet --profile "$work/profile.dat"
    if [ "$rc" -ne 0 ] || [ ! -f "$work/profile.dat" ]; then
        fail profile_should_write_header_and_500_rows "exit status $rc: $err"
    else
        first=$(head -n 1 "$work/profile.dat")
        rows=$(grep -cv '^#' "$work/profile.dat")
        bad=$(awk '!/^#/ && NF != 11' "$work/profile.dat" | wc -l)
        if [ "$first" = "$header" ] && [ "$rows" -ge 500 ] && [ "$bad" -eq 0 ] && [ -z "$out" ]; then
            pass profile_should_write_header_and_500_rows
        else
            fail profile_should_write_header_and_500_rows \
                "header '$first', $rows rows, $bad rows without 11 columns"
        fi
    fi
    leftovers=$(find "$work" -name '*.tmp.*' | wc -l)
    if [ "$leftovers" -eq 0 ]; then
        pass profile_should_leave_no_temporary_file
    else
        fail profile_should_leave_no_temporary_file "$leftovers left"
    fi

    expect_error profile_to_missing_directory_should_exit_4_and_leave_nothing 4 \
        "/nonexistent/dir/x.dat" solve "$work/scene.ini" --profile /nonexistent/dir/x.dat
    if ls /nonexistent/dir/x.dat* >/dev/null 2>&1; then
        fail profile_to_missing_directory_should_leave_no_file
    fi

    # rename() over a directory fails after the temporary was written (even
    # as root): the temporary must be removed and the directory untouched.
    mkdir "$work/target"
    expect_error profile_over_a_directory_should_exit_4_and_leave_no_temporary 4 \
        "target" solve "$work/scene.ini" --profile "$work/target"
    leftovers=$(find "$work" -name '*.tmp.*' | wc -l)
    if [ "$leftovers" -ne 0 ] || [ ! -d "$work/target" ]; then
        fail profile_over_a_directory_should_remove_its_temporary "$leftovers left"
    fi

    # a path that is not a regular file (a named pipe here, /dev/null alike)
    # is written directly: renaming a temporary over it would replace it
    mkfifo "$work/pipe"
    timeout 60 cat "$work/pipe" >"$work/piped.dat" &
    reader=$!
    run sweep "$work/scene.ini" --loads 0.2:0.4:3 --out "$work/pipe" --quiet
    wait "$reader"
    if [ "$rc" -eq 0 ] && [ -p "$work/pipe" ] && [ "$(grep -cv '^#' "$work/piped.dat")" -eq 3 ]; then
        pass sweep_to_a_named_pipe_should_write_through_it_and_keep_it
    else
        fail sweep_to_a_named_pipe_should_write_through_it_and_keep_it \
            "exit status $rc, pipe kept: $([ -p "$work/pipe" ] && echo yes || echo no): $err"
    fi

    # "-" is standard output, not a file of that name (run from $work)
    abs=$(cd "$(dirname "$canopy")" && pwd)/$(basename "$canopy")
    (cd "$work" && "$abs" sweep scene.ini --loads 0.2:0.4:3 --out - --quiet >dash.out 2>dash.err)
    rc=$?
    if [ "$rc" -eq 0 ] && [ ! -e "$work/-" ] && [ "$(grep -cv '^#' "$work/dash.out")" -eq 3 ]; then
        pass sweep_out_dash_should_write_standard_output
    else
        fail sweep_out_dash_should_write_standard_output \
            "exit status $rc, a file '-': $([ -e "$work/-" ] && echo yes || echo no): $(cat "$work/dash.err")"
    fi

    run sweep "$work/scene.ini" --loads 0.2:0.4:3 --out "$work/sweep.dat" --quiet
    if [ "$rc" -eq 0 ] && [ -f "$work/sweep.dat" ] &&
        head -n 1 "$work/sweep.dat" | grep -q '^# P p lambda_theta0 wrinkle_fraction max_Ns max_Ntheta max_lambda_s max_lambda_theta top_height max_rbar zones' &&
        [ "$(grep -cv '^#' "$work/sweep.dat")" -eq 3 ]; then
        pass sweep_should_write_one_row_per_load
    else
        fail sweep_should_write_one_row_per_load "exit status $rc: $err"
    fi
fi

if [ "$skipped" -gt 0 ]; then
    echo "$skipped skipped"
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
