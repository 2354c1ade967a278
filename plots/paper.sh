#!/usr/bin/env bash
# The paper's figures: runs canopy on every scene, writes the data tables to
# OUTDIR/data/*.dat and draws OUTDIR/figures/fig03.png ... fig14.png with the
# gnuplot scripts next to this file (plots/figNN.gp), and the flat family's
# shapes.png, taylor_limit.png, diameter_ratio.png and canopy3d.png
# (plots/shapes.gp, ...; Taylor's limit from plots/taylor.c).
#
#   plots/paper.sh CANOPY OUTDIR
#
#   CANOPY   the canopy executable (build/canopy)
#   OUTDIR   where data/ and figures/ go (the repository's out/ by default
#            through examples/paper.sh and the `figures` CMake target)
#
# Environment:
#   FORMAT=png|svg|pdf   figure format (png: pngcairo, the default)
#   FAST=1               coarser sweeps and short time limits (the figure test);
#                        every figure is still drawn
#   JOBS=N               canopy runs in parallel (default: number of CPUs)
#   CANOPY_TIMEOUT=S     seconds one solve may take before it is abandoned
#                        (default 120, FAST 15)
#   SWEEP_TIMEOUT=S      the same for one sweep (default 600, FAST 60)
#
# plots/work_precision.gp (issue #6) is drawn too when its data
# out/data/work_precision.dat (bench/run.sh) is there and OUTDIR is named out
# (that script reads and writes fixed paths under out/).
#
# A load or scene canopy cannot solve yet (exit 3, or 2 for an unsupported
# scene) costs a warning, not the pipeline: the converged rows of a sweep are
# kept, a missing profile leaves an empty panel saying so, and the warnings are
# repeated at the end and kept in OUTDIR/data/warnings.txt. Exit status: 0 when
# every figure was drawn (even with warnings), 1 on a usage error, 2 when a
# figure script failed.
set -uo pipefail

usage() { awk 'NR > 1 && !/^#/ { exit } NR > 1 { sub(/^# ?/, ""); print }' "$0" >&2; exit 1; }
[ $# -eq 2 ] || usage
canopy=$1
out=$2
case $canopy in /*) ;; *) canopy=$PWD/$canopy ;; esac
[ -x "$canopy" ] || { echo "paper.sh: $canopy is not an executable" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "paper.sh: gnuplot not found (bash .ci/deps.sh)" >&2; exit 1; }

plots=$(cd "$(dirname "$0")" && pwd)
scenes=$(cd "$plots/../examples/scenes" && pwd)
mkdir -p "$out/data" "$out/figures" || exit 1
out=$(cd "$out" && pwd)
data=$out/data
figs=$out/figures

FORMAT=${FORMAT:-png}
case $FORMAT in png | svg | pdf) ;; *) echo "paper.sh: FORMAT must be png, svg or pdf" >&2; exit 1 ;; esac
FAST=${FAST:-0}
JOBS=${JOBS:-$(nproc 2>/dev/null || echo 2)}
# Loads of the sweeps (Figs. 7, 10): one ascending sweep of sweep_n loads,
# geometric from P_from to P_max (a cold solve at any of these loads takes
# well under a second now, and the sweep continues from load to load); each
# onset or disappearance of a wrinkle zone is then refined by refine_n more
# loads. The flat family (shapes, taylor_limit, diameter_ratio, canopy3d):
# eh_n values of E h from 10 to 1e5 and len_n cord lengths L/(2R) = 0.5 ... 2.5.
P_min=0.001
P_max=2.5
if [ "$FAST" = 1 ]; then
    CANOPY_TIMEOUT=${CANOPY_TIMEOUT:-15}
    SWEEP_TIMEOUT=${SWEEP_TIMEOUT:-60}
    P_from=0.1 sweep_n=120 refine_n=8 eh_n=9 len_n=21
else
    CANOPY_TIMEOUT=${CANOPY_TIMEOUT:-120}
    SWEEP_TIMEOUT=${SWEEP_TIMEOUT:-600}
    P_from=$P_min sweep_n=270 refine_n=25 eh_n=21 len_n=41
fi
ncr_list="-0.05 -0.01 -0.03 0" # the slowest first

warnings=$data/warnings.txt
: >"$warnings"
t_start=$(date +%s)

say() { echo "paper.sh: $*" >&2; }
warn() {
    echo "paper.sh: warning: $*" >&2
    echo "$*" >>"$warnings"
}

# run LABEL canopy-args...: one canopy run under the time limit; warns on
# failure. Returns canopy's status (124 when the time limit stopped it).
run() {
    local label=$1 rc err=$data/.err.$BASHPID
    shift
    local limit=$CANOPY_TIMEOUT
    [ "$1" = sweep ] && limit=$SWEEP_TIMEOUT
    timeout "$limit" "$canopy" "$@" 2>"$err"
    rc=$?
    if [ $rc -ne 0 ]; then
        local why
        case $rc in
        124) why="stopped after $limit s" ;;
        2) why="not supported: $(tail -n 1 "$err" | sed 's/^canopy: //')" ;;
        *) why="exit $rc: $(tail -n 1 "$err" | sed 's/^canopy: //' | cut -c1-160)" ;;
        esac
        warn "$label: $why"
    fi
    rm -f "$err"
    return $rc
}

# Background jobs, at most JOBS at a time.
spawn() {
    while [ "$(jobs -rp | wc -l)" -ge "$JOBS" ]; do wait -n; done
    "$@" &
}

# profile NAME SCENE P [--set k=v]...: the meridian at load P -> data/NAME.dat
profile() {
    local name=$1 scene=$2 P=$3
    shift 3
    rm -f "$data/$name.dat"
    say "solve $scene P=$P $*"
    run "$name ($scene, P=$P $*)" solve "$scenes/$scene.ini" --set load.P="$P" "$@" \
        --quiet --profile "$data/$name.dat" >/dev/null || return
    # A sanity check of the deformed meridian: |dz̄| <= |ds̄| = λ_s ds, so a
    # step of z̄ much longer than the step of s means a broken profile.
    local jumps
    jumps=$(awk '!/^#/ && NF { if (n++) { ds = $1 - s; dz = $4 - z; if (dz * dz > 2.25 * ds * ds + 1e-20) j++ }
        s = $1; z = $4 } END { print j + 0 }' "$data/$name.dat")
    [ "$jumps" -eq 0 ] || warn "$name: the profile's zbar jumps at $jumps rows (|dzbar| > 1.5 ds): solver bug, drawn as is"
}

# merge OUT FILE...: one sweep table from several (rows sorted by P, one row a
# load; the header with the most zone columns, shorter rows padded with nan;
# '# failed' lines of loads no file solved are kept).
merge() {
    local dest=$1
    shift
    awk '
        FNR == 1 && /^# P / { if (NF > hn) { hn = NF; header = $0 }; next }
        /^# failed P=/ { p = substr($3, 3); failed[p + 0] = $0; next }
        /^#/ || NF == 0 { next }
        { row[$1 + 0] = $0; nf[$1 + 0] = NF; if (NF > width) width = NF }
        END {
            print header
            for (p in failed) if (!(p in row)) print failed[p]
            for (p in row) {
                line = row[p]
                for (k = nf[p]; k < hn - 1; k++) line = line " nan"
                print line
            }
        }' "$@" | { read -r h; echo "$h"; sort -g -k1,1; } >"$dest.tmp.$$" && mv "$dest.tmp.$$" "$dest"
}

# critical_loads FILE: loads between consecutive converged rows of a sweep where
# a wrinkle zone appears or vanishes, as "Pa Pb" lines.
brackets() {
    awk '!/^#/ && NF { w = ($4 > 0); if (n++ && w != pw) print pp, $1; pw = w; pp = $1 }' "$1"
}

# sweep NAME SCENE [--set k=v]...: data/NAME.dat, the load sweep P_from..P_max.
sweep() {
    local name=$1 scene=$2
    shift 2
    local parts=() dest=$data/$name.dat tmp=$data/.$name
    rm -f "$dest" "$tmp".*
    say "sweep $scene $* (${sweep_n} loads $P_from..$P_max)"
    run "$name: sweep $P_from..$P_max" sweep "$scenes/$scene.ini" "$@" \
        --loads "$P_from:$P_max:$sweep_n" --log --quiet --out "$tmp.main"
    [ -s "$tmp.main" ] && parts+=("$tmp.main")
    [ ${#parts[@]} -gt 0 ] || { warn "$name: no load converged"; return; }
    merge "$dest" "${parts[@]}"
    # Refine where a wrinkle zone appears or vanishes: at the critical loads of
    # `canopy critical` when this canopy has it, else inside the brackets the
    # sweep shows.
    local lo hi k=0 pc
    local crit=()
    if "$canopy" critical --help >/dev/null 2>&1; then
        local json
        json=$(timeout "$CANOPY_TIMEOUT" "$canopy" critical "$scenes/$scene.ini" "$@" \
            --loads "$P_min:$P_max" --json 2>/dev/null)
        # Only the "load" values (each row also has "s", which is no load).
        for pc in $(printf '%s\n' "$json" | grep -oE '"load": *[-+0-9.eE]+' | sed 's/.*: *//' |
            awk -v a="$P_min" -v b="$P_max" '$1 > a && $1 < b'); do
            crit+=("$(awk -v p="$pc" 'BEGIN { printf "%.9g %.9g", p * 0.98, p * 1.02 }')")
        done
    fi
    if [ ${#crit[@]} -eq 0 ]; then
        while read -r lo hi; do crit+=("$lo $hi"); done < <(brackets "$dest")
    fi
    parts=("$dest")
    for pc in "${crit[@]}"; do
        read -r lo hi <<<"$pc"
        k=$((k + 1))
        run "$name: refinement $lo..$hi" sweep "$scenes/$scene.ini" "$@" \
            --loads "$lo:$hi:$refine_n" --quiet --out "$tmp.ref$k"
        [ -s "$tmp.ref$k" ] && parts+=("$tmp.ref$k")
    done
    [ ${#parts[@]} -gt 1 ] && merge "$dest" "${parts[@]}"
    rm -f "$tmp".*
    say "sweep $scene $* done: $(grep -vc '^#' "$dest") loads"
}

# Fig. 3: R(p_trial) of the ideal elliptic canopy with a hole at P = 0.1, around
# the pressure the solver finds, and r_0, r_E of eq. (33) from the profile.
fig03() {
    local P=0.1 p
    rm -f "$data/fig03_reaction.dat" "$data/fig03_geometry.dat"
    profile fig03_profile elliptic_hole $P || return
    p=$(timeout "$CANOPY_TIMEOUT" "$canopy" solve "$scenes/elliptic_hole.ini" --set load.P=$P --json 2>/dev/null |
        awk -F'[:,]' '/"pressure"/ { print $2 + 0 }')
    [ -n "$p" ] || { warn "fig03: no pressure at P=$P"; return; }
    run "fig03: reaction" reaction "$scenes/elliptic_hole.ini" --set load.P=$P \
        --pressures "$(awk -v p="$p" 'BEGIN { printf "%.6g:%.6g", 0.8 * p, 1.8 * p }'):7" \
        --out "$data/fig03_reaction.dat"
    awk -v P=$P '!/^#/ && NF { if (!n++) r0 = $3; rE = $3 }
        END { print "# P r_0 r_E"; print P, r0, rE }' "$data/fig03_profile.dat" \
        >"$data/fig03_geometry.dat.tmp" && mv "$data/fig03_geometry.dat.tmp" "$data/fig03_geometry.dat"
}

# vary NAME SCENE KEY=FROM:TO:N [options]...: data/NAME.dat, the continuation
# in one scene key (canopy sweep --vary) at the scene's load.
vary() {
    local name=$1 scene=$2 range=$3
    shift 3
    rm -f "$data/$name.dat"
    say "sweep $scene --vary $range $*"
    run "$name: sweep --vary $range" sweep "$scenes/$scene.ini" --vary "$range" "$@" \
        --quiet --out "$data/$name.dat"
}

# key SCENE SECTION.KEY: a key's value in a shipped scene file (the flat
# family's dimensions for Taylor's limit; no numbers are typed in here).
key() {
    awk -v sec="${2%%.*}" -v k="${2#*.}" '
        /^\[/ { s = substr($0, 2, index($0, "]") - 2) }
        s == sec && $1 == k && $2 == "=" { v = $3 }
        END { print v }' "$scenes/$1.ini"
}

# Taylor's limit of the flat scene (plots/taylor.c on tests/taylor.h): the
# helper built next to CANOPY by CMake (build/plots/canopy_taylor), else
# compiled here with cc.
taylor_tables() {
    local t=${CANOPY_TAYLOR:-$(dirname "$canopy")/plots/canopy_taylor}
    if [ ! -x "$t" ]; then
        t=$data/.canopy_taylor
        ${CC:-cc} -O2 -std=c11 -I"$plots/../tests" "$plots/taylor.c" -lm -o "$t" ||
            { warn "taylor: plots/taylor.c does not compile"; return; }
    fi
    local P R v L
    P=$(key flat load.P) R=$(key flat shape.radius) v=$(key flat shape.vent) L=$(key flat cords.length)
    "$t" "$P" "$R" "$v" "$L" >"$data/taylor_flat.dat" || warn "taylor: no Taylor shape at L = $L"
    # the cord lengths of diameter_flat_L, finer
    "$t" "$P" "$R" "$v" $(awk -v R="$R" 'BEGIN { for (i = 0; i <= 80; i++) printf "%.6g ", R * (1 + i / 20) }') \
        >"$data/taylor_diameter.dat" || warn "taylor: no Taylor shape at some L"
    [ "$t" = "$data/.canopy_taylor" ] && rm -f "$t"
}

# revolve PROFILE OUT: the deformed meridian of a profile turned about the
# axis, for the 3-D figure: blocks of rows "x y z wrinkled", one per angle
# (5 degrees apart), blank lines between (gnuplot's grid for pm3d).
revolve() {
    [ -s "$1" ] || { rm -f "$2"; return; }
    awk 'BEGIN { print "# x y zbar wrinkled (the deformed meridian turned about the axis)" }
        !/^#/ && NF { n++; r[n] = $5; z[n] = $4; w[n] = $11 }
        END {
            pi = atan2(0, -1)
            for (a = 0; a <= 72; a++) {
                t = 2 * pi * a / 72
                for (i = 1; i <= n; i++) printf "%.9g %.9g %.9g %d\n", r[i] * cos(t), r[i] * sin(t), z[i], w[i]
                print ""
            }
        }' "$1" >"$2.tmp" && mv "$2.tmp" "$2"
}

# The main part is one { ... } block, parsed whole before it runs: bash reads a
# script as it goes, and with background jobs running it once resumed from a
# wrong offset (a syntax error after a 10-minute run).
{
say "canopy: $canopy, data: $data, figures: $figs ($FORMAT), FAST=$FAST, JOBS=$JOBS"
# The long runs first.
for ncr in $ncr_list; do spawn sweep "sweep_parabolic_Ncr$ncr" parabolic_hole --set material.N_cr="$ncr"; done
spawn fig03 # (fast; waits for nothing)
# Figs. 6, 8, 9: parabolic canopy with a hole.
spawn profile parabolic_P0.4_Ncr0 parabolic_hole 0.4
spawn profile parabolic_P0.4_Ncr-0.05 parabolic_hole 0.4 --set material.N_cr=-0.05
for P in 0.01 0.3 1.9; do spawn profile "parabolic_P${P}_Ncr0" parabolic_hole "$P"; done
# Figs. 11, 12: nearly ideal elliptic canopy without a hole.
for P in 0.1 0.3 0.4; do spawn profile "apex_P${P}" elliptic_apex "$P"; done
# Figs. 13, 14: elliptic canopy with a hole at P = 0.3.
spawn profile elliptic_P0.3 elliptic_hole 0.3
spawn profile elliptic_nonuniform_P0.3 elliptic_hole_nonuniform 0.3
spawn profile elliptic_orthotropic_P0.3 elliptic_hole_orthotropic 0.3
# The flat family: meridians at Eh = 10 and 100 (shapes; flat at 100 also for
# canopy3d), Taylor's limit in Eh (taylor_limit), the cord length (diameter_ratio).
for sc in flat cone extended_skirt; do
    for Eh in 10 100; do spawn profile "shape_${sc}_Eh$Eh" "$sc" "$(key "$sc" load.P)" --set material.Eh=$Eh; done
done
spawn vary taylor_flat_Eh flat "material.Eh=10:100000:$eh_n" --log
spawn vary diameter_flat_L flat \
    "cords.length=$(key flat shape.radius):$(awk -v R="$(key flat shape.radius)" 'BEGIN { print 5 * R }'):$len_n" \
    --set material.Eh=1000
spawn taylor_tables
wait
revolve "$data/parabolic_P0.4_Ncr0.dat" "$data/canopy3d_parabolic_P0.4.dat"
revolve "$data/shape_flat_Eh100.dat" "$data/canopy3d_flat_Eh100.dat"
rm -f "$data"/*.tmp.* "$data"/.err.* 2>/dev/null
t_data=$(date +%s)
say "data done in $((t_data - t_start)) s"

status=0
draw() { # draw SCRIPT OUTPUT
    say "gnuplot $(basename "$1") -> $(basename "$2")"
    if ! gnuplot -e "plotdir='$plots'; datadir='$data'; outfile='$2'; fmt='$FORMAT'" "$1"; then
        echo "paper.sh: error: $1 failed" >&2
        status=2
    fi
}
for n in 03 06 07 08 09 10 11 12 13 14; do
    rm -f "$figs/fig$n.$FORMAT"
    draw "$plots/fig$n.gp" "$figs/fig$n.$FORMAT"
done
for n in shapes taylor_limit diameter_ratio canopy3d; do
    rm -f "$figs/$n.$FORMAT"
    draw "$plots/$n.gp" "$figs/$n.$FORMAT"
done
if [ -f "$plots/work_precision.gp" ]; then
    wp=$data/work_precision.dat
    if [ -s "$wp" ] && [ "$(basename "$out")" = out ]; then
        # That script reads out/data/work_precision.dat and writes
        # out/figures/work_precision.png relative to its working directory.
        say "gnuplot work_precision.gp -> work_precision.png"
        (cd "$(dirname "$out")" && gnuplot "$plots/work_precision.gp") ||
            { echo "paper.sh: error: $plots/work_precision.gp failed" >&2; status=2; }
    elif [ -s "$wp" ]; then
        warn "work_precision: plots/work_precision.gp writes under out/, not run for OUTDIR $out"
    else
        warn "work_precision: no data ($wp); plots/work_precision.gp not run"
    fi
fi

say "figures done in $(($(date +%s) - t_data)) s (total $(($(date +%s) - t_start)) s)"
if [ -s "$warnings" ]; then
    say "$(wc -l <"$warnings") warning(s), kept in $warnings:"
    sed 's/^/  /' "$warnings" >&2
fi
exit $status
}
