# shellcheck shell=bash
# Shared by the CLI test scripts (sourced): the scratch folder, the pass /
# fail / skip counters and run, which runs canopy under an optional time
# limit ($limit, default none) and leaves $rc, $out (stdout) and $err
# (stderr). The caller sets $canopy first and calls cli_setup NAME.
passed=0
failed=0
skipped=0

cli_setup() {
    work=$(mktemp -d "${TMPDIR:-/tmp}/canopy_$1.XXXXXX") || exit 2
    trap 'chmod -R u+w "$work" 2>/dev/null; rm -rf "$work"' EXIT
}

pass() { passed=$((passed + 1)); echo "ok    $1"; }
fail() { failed=$((failed + 1)); echo "FAIL  $1${2:+: $2}"; }
skip() { skipped=$((skipped + 1)); echo "skip  $1${2:+: $2}"; }

run() {
    if [ -n "${limit:-}" ]; then
        timeout "$limit" "$canopy" "$@" >"$work/stdout" 2>"$work/stderr"
    else
        "$canopy" "$@" >"$work/stdout" 2>"$work/stderr"
    fi
    rc=$?
    out=$(cat "$work/stdout")
    err=$(cat "$work/stderr")
}
