#!/usr/bin/env bash
# The library keeps no mutable static or global state (what makes it safe to
# use from several threads, check_threads and canopy batch): no object file
# of the static library has a writable data section (.data, .bss, their
# -fdata-sections variants, thread-local .tdata/.tbss) of nonzero size, nor
# a common symbol. Read-only tables (.rodata, .data.rel.ro) are fine.
#
# usage: static_state.sh LIBCANOPY_A
# Exits 0 when clean, 1 naming each offending object and section (and the
# symbols in it), 77 (skipped) without objdump or nm.
set -uo pipefail
lib=$1
command -v objdump >/dev/null && command -v nm >/dev/null || { echo "skip: no objdump/nm"; exit 77; }
bad=$(objdump -h "$lib" | awk '
    / file format / { obj = $1; sub(/:$/, "", obj) }
    $2 ~ /^\.(data|bss|tdata|tbss)(\.|$)/ && $2 !~ /^\.data\.rel\.ro/ && $3 !~ /^0+$/ {
        print obj " " $2 " (0x" $3 " bytes)"
    }') || { echo "objdump -h $lib failed"; exit 1; }
common=$(nm -A "$lib" | awk '$(NF-1) == "C" { print $1 " " $NF " (common)" }') ||
    { echo "nm $lib failed"; exit 1; }
if [ -n "$bad$common" ]; then
    echo "mutable static state in $lib:"
    printf '%s\n' "$bad" "$common" | sed '/^$/d'
    echo "symbols in writable data (nm: b B d D):"
    nm -A "$lib" | awk '$(NF-1) ~ /^[bBdD]$/' | grep -v '\.rel\.ro' | head -20
    exit 1
fi
echo "ok    no object of $(basename "$lib") has writable static data"
