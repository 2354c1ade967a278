#!/usr/bin/env bash
# Bad input to the canopy CLI (issue #7): every malformed or out-of-range
# scene value or --set value is rejected before any solving with exit status
# 2 and one stderr line naming the key (and FILE:LINE for a value in a scene
# file); a convergence failure exits 3; an output that cannot be written
# exits 4 and leaves no file behind. Nothing crashes or hangs (every run is
# under `timeout`).
#
# usage: test_bad_input.sh CANOPY_BINARY REPO_ROOT
# Consistency errors found by canopy_scene_validate (cords not longer than
# r(0), r <= 0 inside (0, Z), ...) name the key but not yet the file and
# line; they are listed as "todo" unless CANOPY_STRICT_LINES=1 is set, which
# makes them failures.
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 CANOPY_BINARY REPO_ROOT" >&2
    exit 2
fi
canopy=$1
root=$2
todo=0
limit=${CANOPY_TEST_TIMEOUT:-60}

# shellcheck source=lib.sh
source "$(dirname "$0")/lib.sh"
cli_setup bad
cd "$work" || exit 2



# expect NAME STATUS TEXTS ARGS...: canopy ARGS exits STATUS with one stderr
# line "canopy: ..." containing every '|'-separated part of TEXTS.
expect() {
    local name=$1 status=$2 texts=$3 t missing=""
    shift 3
    run "$@"
    if [ "$rc" -eq 124 ]; then
        fail "$name" "no exit within ${limit}s"
        return
    elif [ "$rc" -ge 128 ]; then
        fail "$name" "killed by signal $((rc - 128)): $err"
        return
    fi
    IFS='|' read -r -a parts <<<"$texts"
    for t in "${parts[@]}"; do
        [ "${err#*"$t"}" = "$err" ] && missing="$missing '$t'"
    done
    if [ "$rc" -ne "$status" ]; then
        fail "$name" "exit status $rc, expected $status (stderr: $err)"
    elif [ "$(printf '%s\n' "$err" | wc -l)" -ne 1 ] || [ "${err#canopy: }" = "$err" ]; then
        fail "$name" "stderr is not one 'canopy: ' line: $err"
    elif [ -n "$missing" ]; then
        fail "$name" "stderr lacks$missing: $err"
    else
        pass "$name"
    fi
}

# expect_located NAME TEXTS FILE_LINE ARGS...: exit 2 naming TEXTS, and
# FILE_LINE ("file:line:") too, which is only a "todo" until
# canopy_scene_validate knows where each key was set.
expect_located() {
    local name=$1 texts=$2 where=$3
    shift 3
    expect "$name" 2 "$texts" "$@"
    if [ "${err#*"$where"}" = "$err" ]; then
        if [ "${CANOPY_STRICT_LINES:-0}" = 1 ]; then
            fail "${name}_with_file_and_line" "stderr lacks '$where': $err"
        else
            todo=$((todo + 1))
            echo "todo  ${name}_with_file_and_line: stderr lacks '$where'"
        fi
    fi
}

# scene NAME [VAR=VALUE...]: writes NAME.ini, the parabolic canopy with a hole
# with the given keys replaced; a key set to the word DROP is left out.
scene() {
    local name=$1
    shift
    local type=parabola a=-1.9 b=2.9 c=2 height=2 file=DROP R=DROP z0=DROP length=4 \
        model=hooke Eh=1 nu=0.5 N_cr=0 distribution=uniform table=DROP P=0.4 \
        max_iterations=50 extra=""
    [ $# -eq 0 ] || local "$@"
    {
        echo "; $name"
        echo "[shape]"
        for k in type a b c height file R z0; do
            [ "${!k}" = DROP ] || echo "$k = ${!k}"
        done
        echo "[cords]"
        [ "$length" = DROP ] || echo "length = $length"
        echo "[material]"
        for k in model Eh nu N_cr; do
            [ "${!k}" = DROP ] || echo "$k = ${!k}"
        done
        echo "[pressure]"
        for k in distribution table; do
            [ "${!k}" = DROP ] || echo "$k = ${!k}"
        done
        echo "[load]"
        echo "P = $P"
        echo "[solver]"
        echo "max_iterations = $max_iterations"
        [ -z "$extra" ] || printf '%s\n' "$extra"
    } >"$name.ini"
}

# line_of NAME KEY: "NAME.ini:N:" for the line setting KEY.
line_of() { echo "$1.ini:$(grep -n "^$2 =" "$1.ini" | head -n 1 | cut -d: -f1):"; }

# bad_value NAME KEY VALUE [TEXT]: a scene file with KEY = VALUE is rejected
# with exit 2, naming the file, the line and the key (and TEXT).
bad_value() {
    local name=$1 key=$2 value=$3 text=${4:-}
    scene "$name" "$key=$value"
    local where
    where=$(line_of "$name" "$key")
    expect "scene_${name}_should_exit_2_naming_file_line_and_key" 2 \
        "$where|$key${text:+|$text}" solve "$name.ini"
}

# bad_set NAME KEY VALUE [TEXT]: --set KEY=VALUE on a valid scene is rejected
# with exit 2, naming the key.
bad_set() {
    local name=$1 key=$2 value=$3 text=${4:-}
    expect "set_${name}_should_exit_2_naming_the_key" 2 "--set $key=$value${text:+|$text}" \
        solve good.ini --set "$key=$value"
}

scene good
run solve good.ini --quiet
if [ "$rc" -ne 0 ]; then
    fail base_scene_should_solve "exit status $rc: $err"
fi

# ---- wrong type ----------------------------------------------------------------
bad_value eh_text Eh abc "not a number"
bad_value nu_trailing_junk nu 0.5x "not a number"
bad_value length_two_numbers length "4 5" "not a number"
bad_value type_unknown type cylinder "must be one of"
bad_value max_iterations_fraction max_iterations 2.5 "integer"
bad_value max_iterations_text max_iterations ten "not a number"
bad_set eh_text material.Eh abc "not a number"
bad_set model_unknown material.model rubber "must be one of"
bad_set nodes_fraction solver.nodes 2.5 "integer"
# ---- non-finite -----------------------------------------------------------------
bad_value eh_inf Eh inf "finite"
bad_value nu_nan nu nan "finite"
bad_value height_minus_inf height -inf "finite"
bad_set p_inf load.P inf "finite"
bad_set c_nan shape.c NaN "finite"
# ---- empty ------------------------------------------------------------------------
bad_value eh_empty Eh "" "empty"
bad_set p_empty load.P "" "empty"
bad_set p_blank load.P "   " "empty"
# ---- absurdly large -------------------------------------------------------------
bad_value length_huge length 1e300 "1e12"
bad_value p_huge P 1e13 "1e12"
bad_set a_huge shape.a -1e20 "1e12"
bad_value max_iterations_huge max_iterations 1e9 "integer"
bad_value eh_overflow Eh 1e999 ""
# ---- material ranges --------------------------------------------------------------
bad_value eh_zero Eh 0 "positive"
bad_value eh_negative Eh -1 "positive"
bad_value nu_one nu 1 "(-1, 1)"
bad_value nu_minus_one nu -1 "(-1, 1)"
bad_value nu_large nu 1.5 "(-1, 1)"
bad_value ncr_positive N_cr 0.01 "<= 0"
bad_set eh_zero material.Eh 0 "positive"
bad_set nu_one material.nu 1 "(-1, 1)"
bad_set ncr_positive material.N_cr 1e-3 "<= 0"
# ---- unknown keys and sections, malformed lines -------------------------------------
scene unknown_key extra="bogus = 1"
expect scene_unknown_key_should_exit_2_naming_file_line_and_key 2 \
    "$(line_of unknown_key bogus)|bogus" solve unknown_key.ini
printf '[shape]\ntype = parabola\n[shpae]\na = 1\n' >unknown_section.ini
expect scene_unknown_section_should_exit_2_naming_file_and_line 2 \
    "unknown_section.ini:3:|shpae" solve unknown_section.ini
printf '[shape]\ntype = parabola\nthis is not a key\n' >no_equals.ini
expect scene_line_without_equals_should_exit_2_naming_file_and_line 2 \
    "no_equals.ini:3:" solve no_equals.ini
head -c 3000 /dev/zero | tr '\0' x | sed 's/^/a = /' >long_line.ini
expect scene_overlong_line_should_exit_2_naming_file_and_line 2 "long_line.ini:1:" \
    solve long_line.ini
printf '\x00\xff\xfe[\n=\n' >binary.ini
expect scene_binary_garbage_should_exit_2 2 "binary.ini" solve binary.ini
bad_set unknown_key load.bogus 1 "bogus"
bad_set unknown_section nosuch.key 1 "nosuch"
expect set_without_section_should_exit_2_naming_the_key 2 "Eh" solve good.ini --set Eh=1

# ---- consistency of the whole scene ---------------------------------------------------
scene cords_equal length=2
expect_located scene_cords_equal_to_r0_should_exit_2 "[cords] length|r(0)" \
    "$(line_of cords_equal length)" solve cords_equal.ini
scene cords_short length=1
expect_located scene_cords_shorter_than_r0_should_exit_2 "[cords] length" \
    "$(line_of cords_short length)" solve cords_short.ini
expect set_cords_shorter_than_r0_should_exit_2_naming_the_key 2 "[cords] length" \
    solve good.ini --set cords.length=2
scene cords_missing length=DROP
expect scene_without_cords_should_exit_2_naming_the_key 2 "[cords] length" solve cords_missing.ini
scene r_negative a=-3 b=0
expect_located scene_parabola_with_r_negative_inside_should_exit_2 "[shape]|r must be positive" \
    "$(line_of r_negative a)" solve r_negative.ini
scene r_zero_dip a=2 b=-4 c=2 height=1.5
expect_located scene_parabola_touching_the_axis_inside_should_exit_2 "[shape]|r must be positive" \
    "$(line_of r_zero_dip a)" solve r_zero_dip.ini
scene ellipse_beyond type=ellipse a=DROP b=DROP R=3.3 z0=1 c=2 height=3.5 length=6
expect_located scene_ellipse_top_beyond_its_tip_should_exit_2 "[shape] height" \
    "$(line_of ellipse_beyond height)" solve ellipse_beyond.ini
scene missing_b b=DROP
expect scene_parabola_without_b_should_exit_2_naming_the_key 2 "[shape] b" solve missing_b.ini

# ---- data files ------------------------------------------------------------------------
table_scene() { scene "$1" type=table a=DROP b=DROP c=DROP height=DROP file="$1.dat" "${@:2}"; }
printf '# z r\n0 2\n0.5 2.5\n0.4 2.6\n2 1\n' >z_back.dat
table_scene z_back
expect scene_table_with_z_decreasing_should_exit_2_naming_file_and_line 2 \
    "z_back.dat:4:|[shape] file|increase" solve z_back.ini
printf '0 2\n0.5 2.5\n0.5 2.6\n2 1\n' >z_equal.dat
table_scene z_equal
expect scene_table_with_repeated_z_should_exit_2_naming_file_and_line 2 \
    "z_equal.dat:3:|[shape] file" solve z_equal.ini
printf '0 2\n0.5 2.5\n1 0\n2 1\n' >r_zero.dat
table_scene r_zero
expect scene_table_with_r_zero_inside_should_exit_2_naming_file_and_line 2 \
    "r_zero.dat:3:|[shape] file|r must be positive" solve r_zero.ini
printf '0 2\n0.5 -2.5\n1 2\n2 1\n' >r_negative.dat
table_scene r_negative_table file=r_negative.dat
expect scene_table_with_r_negative_inside_should_exit_2_naming_file_and_line 2 \
    "r_negative.dat:2:|[shape] file" solve r_negative_table.ini
printf '0 2\n0.5 2.5\n1 abc\n2 1\n' >r_text.dat
table_scene r_text
expect scene_table_with_text_should_exit_2_naming_file_and_line 2 \
    "r_text.dat:3:|[shape] file" solve r_text.ini
printf '0 2\n0.5 2.5\n1 inf\n2 1\n' >r_inf.dat
table_scene r_inf
expect scene_table_with_inf_should_exit_2_naming_file_and_line 2 \
    "r_inf.dat:3:|[shape] file|finite" solve r_inf.ini
table_scene table_missing file=none.dat
expect scene_table_file_missing_should_exit_2_naming_key_and_file 2 \
    "[shape] file|none.dat" solve table_missing.ini
mkdir table_dir.dat
table_scene table_dir
expect scene_table_file_a_directory_should_exit_2_naming_key_and_file 2 \
    "[shape] file|table_dir.dat" solve table_dir.ini

# ---- knot shapes: meridian files, flat, cone, extended skirt ---------------------
# knot_scene NAME SHAPE_LINES...: a soft flat-family scene whose [shape] holds
# the given lines.
knot_scene() {
    local name=$1
    shift
    {
        echo "; $name"
        echo "[shape]"
        printf '%s\n' "$@"
        echo "[cords]"
        echo "length = 2"
        echo "[material]"
        echo "Eh = 1"
        echo "[load]"
        echo "P = 1"
    } >"$name.ini"
}
meridian_scene() { knot_scene "$1" "type = meridian" "file = $1.dat"; }
printf '# r z\n1 0\n0 0.5\n0.1 0.6\n' >m_r_zero.dat
meridian_scene m_r_zero
expect scene_meridian_with_r_zero_inside_should_exit_2_naming_file_line_and_reason 2 \
    "m_r_zero.dat:3:|[shape] file|r must be positive" solve m_r_zero.ini
printf '1 0\n-0.5 0.5\n0.1 0.6\n' >m_r_negative.dat
meridian_scene m_r_negative
expect scene_meridian_with_r_negative_should_exit_2_naming_file_line_and_reason 2 \
    "m_r_negative.dat:2:|[shape] file|r must be positive" solve m_r_negative.ini
printf '1 0\nnan 0.5\n0.1 0.6\n' >m_nan.dat
meridian_scene m_nan
expect scene_meridian_with_nan_should_exit_2_naming_file_line_and_reason 2 \
    "m_nan.dat:2:|[shape] file|finite" solve m_nan.ini
printf '# only the skirt\n1 0\n' >m_one_row.dat
meridian_scene m_one_row
expect scene_meridian_with_one_row_should_exit_2_naming_file_line_and_reason 2 \
    "m_one_row.dat:2:|[shape] file|at least 2 rows" solve m_one_row.ini
printf '1 0\n0.5 0\n0.5 0\n0.1 0\n' >m_repeated.dat
meridian_scene m_repeated
expect scene_meridian_with_a_repeated_row_should_exit_2_naming_file_line_and_reason 2 \
    "m_repeated.dat:3:|[shape] file|repeats the previous row" solve m_repeated.ini
knot_scene m_missing "type = meridian" "file = none.dat"
expect scene_meridian_file_missing_should_exit_2_naming_key_and_file 2 \
    "[shape] file|none.dat" solve m_missing.ini
printf '1 0\n0.5 0.5\n0 0.6\n' >m_apex.dat
meridian_scene m_apex
expect scene_meridian_without_a_vent_should_exit_2_naming_the_reason 2 \
    "r(Z) = 0|without a hole" solve m_apex.ini
# an extended skirt written as an r(z) table: every row has r > 0, the spline
# between the first two rows does not
printf '# z r\n0 0.978\n0.05 0.989\n0.0976 1\n0.1 0.6\n0.15 0.3\n0.2 0.1\n' >spline_dip.dat
knot_scene spline_dip "type = table" "file = spline_dip.dat"
expect scene_table_whose_spline_crosses_the_axis_should_exit_2_naming_file_line_and_reason 2 \
    "spline_dip.dat:2:|[shape] file|cubic spline|r must stay positive" solve spline_dip.ini
knot_scene flat_wide_vent "type = flat" "radius = 1" "vent = 1.5"
expect scene_flat_with_vent_wider_than_radius_should_exit_2_naming_the_key 2 \
    "[shape] vent = 1.5|radius = 1" solve flat_wide_vent.ini
knot_scene flat_no_vent "type = flat" "radius = 1"
expect scene_flat_without_vent_should_exit_2_naming_the_key 2 "[shape] vent is required" \
    solve flat_no_vent.ini
knot_scene cone_steep "type = cone" "radius = 1" "vent = 0.1" "angle = 90"
expect scene_cone_at_90_degrees_should_exit_2_naming_file_line_and_key 2 \
    "cone_steep.ini:6:|[shape] angle = 90|[0, 90)" solve cone_steep.ini
knot_scene skirt_past_axis "type = extended_skirt" "radius = 1" "vent = 0.1" \
    "skirt_length = 2" "skirt_angle = 60"
expect scene_extended_skirt_past_the_axis_should_exit_2_naming_the_keys 2 \
    "[shape] skirt_length = 2|skirt_angle = 60|must be positive" solve skirt_past_axis.ini
knot_scene flat_good "type = flat" "radius = 1" "vent = 0.1"
expect set_skirt_angle_negative_should_exit_2_naming_the_key 2 \
    "--set shape.skirt_angle=-5|[0, 90)" solve flat_good.ini --set shape.skirt_angle=-5
expect march_on_a_flat_disk_should_exit_2_as_unsupported 2 \
    "solver.method = march|type = flat is unsupported" solve flat_good.ini --set solver.method=march
run solve flat_good.ini --set solver.method=march --json
if [ "$rc" -eq 2 ] && [ "${out#*\"unsupported\"}" != "$out" ]; then
    pass march_on_a_flat_disk_should_report_status_unsupported
else
    fail march_on_a_flat_disk_should_report_status_unsupported "rc=$rc: $out"
fi

pressure_scene() { scene "$1" distribution=table table="$1.dat"; }
printf '0.1 1\n1 1\n' >p_late.dat
pressure_scene p_late
expect scene_pressure_table_not_starting_at_0_should_exit_2 2 \
    "p_late.dat:1:|[pressure] table|[0, 1]" solve p_late.ini
printf '0 1\n0.9 1\n' >p_short.dat
pressure_scene p_short
expect scene_pressure_table_not_reaching_1_should_exit_2 2 \
    "p_short.dat:2:|[pressure] table|[0, 1]" solve p_short.ini
printf '0 1\n0.5 -0.2\n1 1\n' >p_negative.dat
pressure_scene p_negative
expect scene_pressure_table_negative_should_exit_2 2 \
    "p_negative.dat:2:|[pressure] table|>= 0" solve p_negative.ini
printf '0 0\n1 0\n' >p_zero.dat
pressure_scene p_zero
expect scene_pressure_table_zero_everywhere_should_exit_2 2 "[pressure] table|zero" solve p_zero.ini
scene p_missing distribution=table
expect scene_pressure_table_required_should_exit_2 2 "[pressure] table" solve p_missing.ini

# ---- missing and unreadable scene files ---------------------------------------------------
expect missing_scene_file_should_exit_2_naming_it 2 "none.ini|No such file" solve none.ini
mkdir dir.ini
expect directory_as_scene_file_should_exit_2_naming_it 2 "dir.ini" solve dir.ini
if [ "$(id -u)" -ne 0 ]; then
    cp good.ini unreadable.ini
    chmod 000 unreadable.ini
    expect unreadable_scene_file_should_exit_2_naming_it 2 "unreadable.ini|ermission" \
        solve unreadable.ini
else
    echo "note  unreadable_scene_file: skipped as root (chmod 000 does not stop root);" \
        "directory_as_scene_file covers a file that opens but cannot be read"
fi

# ---- nothing is written on input errors -----------------------------------------------------
run sweep good.ini --loads 0.2:0.4:3 --out never.dat --set material.nu=2
if [ "$rc" -eq 2 ] && [ ! -e never.dat ] && [ -z "$(find . -name '*.tmp.*')" ]; then
    pass input_error_should_write_no_output_file
else
    fail input_error_should_write_no_output_file "rc=$rc"
fi

# ---- convergence failure: exit 3, complete output ----------------------------------------------
expect convergence_failure_should_exit_3 3 "no solution" solve good.ini --set solver.max_iterations=1 --set solver.max_cont_steps=1
run sweep good.ini --loads 0.4:0.5:2 --set solver.max_iterations=1 --set solver.max_cont_steps=1 --out failed.dat --quiet
if [ "$rc" -eq 3 ] && [ "$(grep -c '^# failed P=' failed.dat 2>/dev/null)" = 2 ] &&
    [ -z "$(find . -name '*.tmp.*')" ]; then
    pass sweep_with_failed_loads_should_exit_3_and_write_the_whole_table
else
    fail sweep_with_failed_loads_should_exit_3_and_write_the_whole_table "rc=$rc: $err"
fi

# ---- outputs that cannot be written: exit 4, nothing left behind --------------------------------
mkdir ro
if [ "$(id -u)" -ne 0 ]; then
    chmod 555 ro
    target=ro/profile.dat
else
    # root writes into a mode-555 directory; /proc refuses new files even to root.
    target=/proc/self/canopy_profile.dat
fi
expect profile_into_read_only_dir_should_exit_4 4 "$target" solve good.ini --quiet --profile "$target"
if [ -n "$(ls -A "$(dirname "$target")" 2>/dev/null | grep canopy_profile)" ] ||
    [ -n "$(ls -A ro)" ]; then
    fail profile_into_read_only_dir_should_leave_nothing
fi
expect sweep_into_missing_dir_should_exit_4 4 "nodir/sweep.dat" \
    sweep good.ini --loads 0.2:0.2:1 --out nodir/sweep.dat --quiet
if [ -e /dev/full ]; then
    timeout "$limit" "$canopy" solve good.ini >/dev/full 2>"$work/stderr"
    rc=$?
    if [ "$rc" -eq 4 ]; then
        pass full_standard_output_should_exit_4
    else
        fail full_standard_output_should_exit_4 "exit status $rc"
    fi
fi
chmod -R u+w ro

[ "$todo" -gt 0 ] && echo "$todo todo (set CANOPY_STRICT_LINES=1 to make them failures)"
echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
