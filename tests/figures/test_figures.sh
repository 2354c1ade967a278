#!/usr/bin/env bash
# The figure pipeline: runs plots/paper.sh in its reduced mode (FAST=1: coarser
# sweeps, short time limits, every figure still drawn) and checks that each
# figure is a real PNG of the expected size that is not blank, and that each
# data table starts with a '#' header.
#
#   tests/figures/test_figures.sh CANOPY SOURCE_DIR [WORK_DIR]
#
# "Not blank" without new dependencies: gnuplot renders an empty PNG of the same
# size with the same terminal; a figure must differ from it and be several times
# larger (curves, labels and tics compress far worse than a white page).
set -uo pipefail
[ $# -ge 2 ] || { echo "usage: $0 CANOPY SOURCE_DIR [WORK_DIR]" >&2; exit 2; }
canopy=$1
src=$2
work=${3:-}
if [ -z "$work" ]; then
    work=$(mktemp -d)
    trap 'rm -rf "$work"' EXIT
fi
out=$work/out
rm -rf "$out"
mkdir -p "$out"
fail=0
bad() {
    echo "FAIL: $*" >&2
    fail=1
}

start=$(date +%s)
FAST=1 FORMAT=png bash "$src/plots/paper.sh" "$canopy" "$out"
rc=$?
echo "test_figures: plots/paper.sh (FAST=1) took $(($(date +%s) - start)) s, exit $rc" >&2
[ $rc -eq 0 ] || bad "plots/paper.sh exited with $rc"

# Sizes of plots/common.gp: 1000x700, the 3x2 panel figures 1100x1000.
size_of() { case $1 in fig09 | fig12 | shapes) echo "1100 1000" ;; *) echo "1000 700" ;; esac; }

# u32 BYTES-OFFSET FILE: the big-endian 32-bit number at that offset.
u32() { od -An -tu1 -j "$1" -N4 "$2" | awk '{ print (($1 * 256 + $2) * 256 + $3) * 256 + $4 }'; }

declare -A blank
blank_png() { # W H -> path of an empty PNG of that size
    local f=$work/blank_$1x$2.png
    if [ ! -s "$f" ]; then
        gnuplot -e "set encoding utf8; set terminal pngcairo size $1, $2 enhanced font 'Sans,14' linewidth 1.5; \
            set output '$f'; unset border; unset tics; unset key; plot [0:1][0:1] NaN notitle" ||
            bad "gnuplot could not render a blank $1x$2 PNG"
    fi
    echo "$f"
}

for n in fig03 fig06 fig07 fig08 fig09 fig10 fig11 fig12 fig13 fig14 \
    shapes taylor_limit diameter_ratio canopy3d; do
    f=$out/figures/$n.png
    if [ ! -s "$f" ]; then
        bad "$n.png missing"
        continue
    fi
    sig=$(od -An -tx1 -N8 "$f" | tr -d ' \n')
    [ "$sig" = 89504e470d0a1a0a ] || { bad "$n.png is not a PNG (signature $sig)"; continue; }
    chunk=$(od -An -c -j12 -N4 "$f" | tr -d ' \n')
    [ "$chunk" = IHDR ] || { bad "$n.png: first chunk is '$chunk', not IHDR"; continue; }
    w=$(u32 16 "$f")
    h=$(u32 20 "$f")
    read -r ew eh <<<"$(size_of "$n")"
    [ "$w" = "$ew" ] && [ "$h" = "$eh" ] || bad "$n.png is ${w}x$h, expected ${ew}x$eh"
    b=$(blank_png "$w" "$h")
    bs=$(stat -c %s "$b")
    fs=$(stat -c %s "$f")
    if cmp -s "$f" "$b"; then
        bad "$n.png is blank"
    elif [ "$fs" -lt $((4 * bs)) ] || [ "$fs" -lt 10000 ]; then
        bad "$n.png is nearly blank ($fs bytes; an empty ${w}x$h PNG is $bs bytes)"
    else
        echo "ok $n.png ${w}x$h, $fs bytes"
    fi
done

ndat=0
for d in "$out"/data/*.dat; do
    [ -e "$d" ] || continue
    ndat=$((ndat + 1))
    head -c1 "$d" | grep -q '#' || bad "$(basename "$d") does not start with a '#' header"
done
[ "$ndat" -gt 0 ] || bad "no data tables in $out/data"
echo "ok $ndat data tables with '#' headers"
[ -s "$out/data/warnings.txt" ] && echo "test_figures: $(wc -l <"$out/data/warnings.txt") pipeline warning(s) above (missing solver features, not failures)" >&2
exit $fail
