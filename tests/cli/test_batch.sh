#!/usr/bin/env bash
# Tests of canopy batch: JSON Lines over the example scenes, the same with one
# thread and with two (but for cpu_seconds), in input order, each line equal
# to canopy solve --json of its scene; scenes that cannot be read or solved
# are lines of their own and set the exit status while the others are
# solved; bad --jobs values; --out, --set, --verify and the help.
#
# usage: test_batch.sh CANOPY_BINARY REPO_ROOT
# Prints one line per test and a final "N passed, M failed"; exits 1 if any
# test failed.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 CANOPY_BINARY REPO_ROOT" >&2
    exit 2
fi
canopy=$1
root=$2
limit=${CANOPY_TEST_TIMEOUT:-120} # read by run (lib.sh)
export limit

# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
cli_setup batch

# The fields of a batch line, one "key": value a line, without "scene" and
# cpu_seconds, setup_seconds (the only fields that may differ between runs). Splitting at
# ', "' splits between fields only: inside wrinkle_zones a number follows.
line_fields() {
    sed -e 's/^{"scene": "[^"]*", //' -e 's/}$//' -e 's/, "/\n"/g' | grep -vE '^"(cpu|setup)_seconds"'
}
# The same fields from the pretty object of solve --json.
pretty_fields() {
    sed -e '1d' -e '$d' -e 's/^  //' -e 's/,$//' | grep -vE '^"(cpu|setup)_seconds"'
}
without_cpu() {
    sed -e 's/, "cpu_seconds": [^,}]*//' -e 's/, "setup_seconds": [^,}]*//' "$@"
}

# ---- usage ----------------------------------------------------------------------------------
# expect_usage NAME TEXT ARGS...: canopy ARGS exits 1 with one stderr line containing TEXT.
expect_usage() {
    local name=$1 text=$2
    shift 2
    run "$@"
    if [ "$rc" -ne 1 ]; then
        fail "$name" "exit status $rc, expected 1 (stderr: $err)"
    elif [ "$(printf '%s\n' "$err" | wc -l)" -ne 1 ] || [ "${err#*"$text"}" = "$err" ]; then
        fail "$name" "stderr is not one line naming '$text': $err"
    elif [ -n "$out" ]; then
        fail "$name" "wrote to standard output: $out"
    else
        pass "$name"
    fi
}
flat="$root/examples/scenes/flat.ini"
expect_usage batch_without_scenes_should_exit_1 "at least one SCENE" batch
expect_usage batch_with_only_options_should_exit_1 "at least one SCENE" batch --jobs 2
for bad in abc -1 1.5 2x 100000 ""; do
    expect_usage "jobs_'$bad'_should_exit_1_naming_the_value" "--jobs '$bad'" batch "$flat" --jobs "$bad"
done
expect_usage jobs_without_value_should_exit_1 "--jobs" batch "$flat" --jobs
expect_usage json_is_no_batch_option "--json" batch "$flat" --json

run batch --help
if [ "$rc" -eq 0 ] && [ "${out#*--jobs}" != "$out" ] && [ "${out#*JSON Lines}" != "$out" ]; then
    pass batch_help_should_describe_jobs_and_json_lines
else
    fail batch_help_should_describe_jobs_and_json_lines "rc=$rc"
fi
run --help
if [ "$rc" -eq 0 ] && [ "${out#*canopy batch SCENE...}" != "$out" ] && [ "${out#*--jobs N}" != "$out" ]; then
    pass main_help_should_list_batch
else
    fail main_help_should_list_batch "rc=$rc"
fi

# ---- the example scenes ---------------------------------------------------------------------
scenes=("$root"/examples/scenes/*.ini)
if [ ! -f "${scenes[0]}" ]; then
    skip example_scenes "no scenes in $root/examples/scenes"
    echo "$passed passed, $failed failed"
    [ "$failed" -eq 0 ]
    exit
fi
n=${#scenes[@]}

run batch "${scenes[@]}" --jobs 1
cp "$work/stdout" "$work/jobs1.jsonl"
if [ "$rc" -eq 0 ] && [ "$(wc -l <"$work/jobs1.jsonl")" -eq "$n" ] && [ -z "$err" ]; then
    pass batch_should_write_one_line_per_scene_and_nothing_on_stderr
else
    fail batch_should_write_one_line_per_scene_and_nothing_on_stderr "rc=$rc, $(wc -l <"$work/jobs1.jsonl") lines, stderr: $err"
fi

run batch "${scenes[@]}" --jobs 2
cp "$work/stdout" "$work/jobs2.jsonl"
if [ "$rc" -eq 0 ] && cmp -s <(without_cpu "$work/jobs1.jsonl") <(without_cpu "$work/jobs2.jsonl"); then
    pass two_jobs_should_equal_one_job_byte_for_byte_but_cpu_seconds
else
    fail two_jobs_should_equal_one_job_byte_for_byte_but_cpu_seconds "rc=$rc: $(diff <(without_cpu "$work/jobs1.jsonl") <(without_cpu "$work/jobs2.jsonl") | head -4)"
fi
if grep -q '"cpu_seconds": [0-9]' "$work/jobs2.jsonl"; then
    pass lines_should_have_cpu_seconds
else
    fail lines_should_have_cpu_seconds
fi

# The slowest scenes first, so that with two threads later scenes finish first.
reversed=()
for ((i = n - 1; i >= 0; i--)); do reversed+=("${scenes[i]}"); done
for order in forward reversed; do
    if [ "$order" = forward ]; then list=("${scenes[@]}"); else list=("${reversed[@]}"); fi
    run batch "${list[@]}" --jobs 2
    bad=""
    i=0
    while IFS= read -r line; do
        case $line in "{\"scene\": \"${list[i]}\", \"status\": \"converged\""*) ;; *) bad="$bad $i" ;; esac
        i=$((i + 1))
    done <"$work/stdout"
    if [ "$rc" -eq 0 ] && [ "$i" -eq "$n" ] && [ -z "$bad" ]; then
        pass "lines_should_be_in_input_order_$order"
    else
        fail "lines_should_be_in_input_order_$order" "rc=$rc, $i lines, out of place:$bad"
    fi
done

bad=""
i=0
for s in "${scenes[@]}"; do
    i=$((i + 1))
    "$canopy" solve "$s" --json >"$work/solve.json" 2>/dev/null
    sed -n "${i}p" "$work/jobs2.jsonl" | line_fields >"$work/line.fields"
    if [ "$(wc -l <"$work/line.fields")" -lt 20 ] ||
        ! pretty_fields <"$work/solve.json" | cmp -s - "$work/line.fields"; then
        bad="$bad $(basename "$s")"
    fi
done
if [ -z "$bad" ]; then
    pass each_line_should_have_the_fields_of_solve_json
else
    fail each_line_should_have_the_fields_of_solve_json "differ:$bad"
fi

# ---- failed scenes in the middle --------------------------------------------------------------
cone="$root/examples/scenes/cone.ini"
printf '[load]\nP = 0.4\nbogus_key = 1\n' >"$work/invalid.ini"
# two sections [solver]: the later keys are added to the scene's
{ cat "$root/examples/scenes/parabolic_hole.ini"; printf '\n[solver]\nmax_iterations = 1\nmax_cont_steps = 1\n'; } \
    >"$work/noconv.ini"

run batch "$flat" "$work/missing.ini" "$work/invalid.ini" "$cone" --jobs 2
l1=$(sed -n 1p "$work/stdout") l2=$(sed -n 2p "$work/stdout") l3=$(sed -n 3p "$work/stdout") l4=$(sed -n 4p "$work/stdout")
if [ "$rc" -eq 2 ] && [ "$(wc -l <"$work/stdout")" -eq 4 ] &&
    [ "${l1#*\"status\": \"converged\"}" != "$l1" ] && [ "${l4#*\"status\": \"converged\"}" != "$l4" ] &&
    [ "${l2#\{\"scene\": \""$work"/missing.ini\", \"status\": \"io\", \"message\": \"*missing.ini}" != "$l2" ] &&
    [ "${l3#\{\"scene\": \""$work"/invalid.ini\", \"status\": \"invalid\", \"message\": \"*bogus_key}" != "$l3" ]; then
    pass invalid_scenes_should_be_lines_with_status_and_message_and_exit_2
else
    fail invalid_scenes_should_be_lines_with_status_and_message_and_exit_2 "rc=$rc out=$out"
fi
if [ "$(printf '%s\n' "$err" | grep -c '^canopy: ')" -eq 2 ] && [ "${err#*missing.ini}" != "$err" ] &&
    [ "${err#*bogus_key}" != "$err" ]; then
    pass failed_scenes_should_be_named_on_stderr
else
    fail failed_scenes_should_be_named_on_stderr "stderr: $err"
fi
if cmp -s <(sed -n 4p "$work/stdout" | without_cpu) <(grep -F "\"$cone\"" "$work/jobs1.jsonl" | without_cpu); then
    pass a_scene_after_a_failure_should_be_solved_as_alone
else
    fail a_scene_after_a_failure_should_be_solved_as_alone
fi

run batch "$flat" "$work/noconv.ini" "$cone"
l2=$(sed -n 2p "$work/stdout")
if [ "$rc" -eq 3 ] && [ "$(grep -c '"status": "converged"' "$work/stdout")" -eq 2 ] &&
    [ "${l2#\{\"scene\": \""$work"/noconv.ini\", \"status\": \"noconv\", \"message\": \"}" != "$l2" ]; then
    pass unsolved_scene_should_be_a_line_with_status_and_message_and_exit_3
else
    fail unsolved_scene_should_be_a_line_with_status_and_message_and_exit_3 "rc=$rc out=$out"
fi
run batch "$work/noconv.ini" "$work/invalid.ini" --jobs 2
if [ "$rc" -eq 2 ] && [ "$(wc -l <"$work/stdout")" -eq 2 ]; then
    pass invalid_input_should_take_precedence_over_a_failed_solve
else
    fail invalid_input_should_take_precedence_over_a_failed_solve "rc=$rc"
fi

# ---- options --------------------------------------------------------------------------------
run batch "$flat" "$cone" --set load.P=0.5 --set solver.rtol=1e-7 --jobs auto
if [ "$rc" -eq 0 ] && [ "$(grep -c '"load": 0.5,' "$work/stdout")" -eq 2 ]; then
    pass set_should_apply_to_every_scene
else
    fail set_should_apply_to_every_scene "rc=$rc out=$out"
fi
run batch "$flat" "$cone" --set nosuch.key=1 --jobs 0
if [ "$rc" -eq 2 ] && [ "$(grep -c '"status": "invalid".*nosuch' "$work/stdout")" -eq 2 ]; then
    pass bad_set_should_make_every_scene_invalid
else
    fail bad_set_should_make_every_scene_invalid "rc=$rc out=$out"
fi
run batch "$flat" "$cone" --verify
if [ "$rc" -eq 0 ] && [ "$(grep -c '"defect": ' "$work/stdout")" -eq 2 ]; then
    pass verify_should_add_the_defect_to_every_line
else
    fail verify_should_add_the_defect_to_every_line "rc=$rc out=$out"
fi

run batch "${scenes[@]}" --jobs 2 --out "$work/out.jsonl" --quiet
if [ "$rc" -eq 0 ] && [ -z "$out" ] && cmp -s <(without_cpu "$work/out.jsonl") <(without_cpu "$work/jobs1.jsonl") &&
    [ -z "$(find "$work" -name 'out.jsonl.tmp.*')" ]; then
    pass out_should_write_the_same_lines_to_the_file
else
    fail out_should_write_the_same_lines_to_the_file "rc=$rc"
fi
run batch "$flat" --out "$work/no_such_dir/out.jsonl"
if [ "$rc" -eq 4 ] && [ ! -e "$work/no_such_dir" ] && [ "${err#*no_such_dir}" != "$err" ]; then
    pass unwritable_out_should_exit_4
else
    fail unwritable_out_should_exit_4 "rc=$rc err=$err"
fi

if [ "$skipped" -gt 0 ]; then
    echo "$skipped skipped"
fi
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
