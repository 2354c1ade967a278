#!/usr/bin/env bash
# Throughput of canopy batch: scenes per second against the number of
# threads. The scenes are the example scenes (examples/scenes/*.ini), each at
# its own load.P times every factor of FACTORS, written to a scratch folder
# (relative data paths made absolute). Each --jobs value runs REPEAT times;
# the best wall time counts. The outputs of every --jobs value must agree
# but for cpu_seconds and setup_seconds, or the script fails.
#
# usage: bench/batch.sh [BUILD_DIR] [--jobs "1 2"] [--repeat R] [--factors "0.8 0.9 1 1.1 1.2"]
# BUILD_DIR (default build) holds the canopy binary. Prints a table
#   # jobs wall_s scenes_per_s speedup cpu_s
# (cpu_s: the sum of the lines' cpu_seconds, the solver's busy time).
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=$root/build
case ${1:-} in -* | "") ;; *) build=$1; shift ;; esac
jobs="1 2"
repeat=3
factors="0.8 0.9 1 1.1 1.2"
while [ $# -gt 0 ]; do
    case $1 in
    --jobs) jobs=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --factors) factors=$2; shift 2 ;;
    *) echo "usage: $0 [BUILD_DIR] [--jobs \"1 2\"] [--repeat R] [--factors \"F...\"]" >&2; exit 1 ;;
    esac
done
canopy=$build/canopy
[ -x "$canopy" ] || { echo "$0: no $canopy (build first)" >&2; exit 1; }

work=$(mktemp -d "${TMPDIR:-/tmp}/canopy_bench_batch.XXXXXX")
trap 'rm -rf "$work"' EXIT

# ---- the scenes ----------------------------------------------------------------------------
scenes=()
for s in "$root"/examples/scenes/*.ini; do
    dir=$(dirname "$s")
    # load.P of the scene (0.4 when it sets none)
    P=$(awk -F= '/^[[:space:]]*\[/ { sec = $0; gsub(/[][[:space:]]/, "", sec) }
                 sec == "load" && $1 ~ /^[[:space:]]*P[[:space:]]*$/ { gsub(/[[:space:]]/, "", $2); p = $2 }
                 END { print (p == "" ? 0.4 : p) }' "$s")
    for f in $factors; do
        out="$work/$(basename "$s" .ini)_x$f.ini"
        sed -E "s#^([[:space:]]*(file|table)[[:space:]]*=[[:space:]]*)([^/[:space:]][^[:space:]]*)#\1$dir/\3#" "$s" >"$out"
        # a second [load] section: its P is the later value, which counts
        printf '\n[load]\nP = %s\n' "$(awk -v p="$P" -v f="$f" 'BEGIN { printf "%.6g", p * f }')" >>"$out"
        scenes+=("$out")
    done
done
n=${#scenes[@]}

now() { date +%s.%N; }
echo "# canopy batch: $n scenes (the $((n / $(wc -w <<<"$factors"))) example scenes, load.P times $factors), best of $repeat"
echo "# $(nproc) online CPUs, $(uname -m), load average before: $(cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || echo ?)"
echo "# command: canopy batch SCENES... --jobs J --quiet --out FILE"
echo "# jobs wall_s scenes_per_s speedup cpu_s"
base=""
for j in $jobs; do
    best=""
    for ((r = 0; r < repeat; r++)); do
        t0=$(now)
        rc=0
        "$canopy" batch "${scenes[@]}" --jobs "$j" --quiet --out "$work/jobs$j.jsonl" 2>"$work/stderr" || rc=$?
        t1=$(now)
        [ "$rc" -le 3 ] || { echo "$0: canopy batch --jobs $j exited $rc: $(cat "$work/stderr")" >&2; exit 1; }
        best=$(awk -v a="$t0" -v b="$t1" -v best="$best" 'BEGIN { t = b - a; print (best == "" || t < best) ? t : best }')
    done
    sed -e 's/, "cpu_seconds": [^,}]*//' -e 's/, "setup_seconds": [^,}]*//' "$work/jobs$j.jsonl" >"$work/jobs$j.cmp"
    first=${first:-$j}
    cmp -s "$work/jobs$first.cmp" "$work/jobs$j.cmp" ||
        { echo "$0: --jobs $j and --jobs $first disagree beyond cpu_seconds and setup_seconds" >&2; exit 1; }
    base=${base:-$best}
    cpu=$(grep -o '"cpu_seconds": [0-9.e+-]*' "$work/jobs$j.jsonl" | awk '{ s += $2 } END { printf "%.3g", s }')
    awk -v j="$j" -v t="$best" -v n="$n" -v b="$base" -v c="$cpu" \
        'BEGIN { printf "%d %.3f %.1f %.2f %s\n", j, t, n / t, b / t, c }'
done
conv=$(grep -c '"status": "converged"' "$work/jobs$first.jsonl" || true)
echo "# $conv of $n scenes converged"
