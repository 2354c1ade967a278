#!/usr/bin/env bash
# Installs the build tree into a temporary prefix and builds examples/embed
# out of tree against the installed package, four ways: find_package with the
# shared and with the static library, pkg-config with the shared and with the
# static library (the Makefile). Each program must run and print one row per
# load; the installed CLI must run from its prefix (relative RPATH).
#
# usage: test_embed.sh BUILD_DIR REPO_ROOT
set -u

if [ $# -ne 2 ]; then
    echo "usage: $0 BUILD_DIR REPO_ROOT" >&2
    exit 2
fi
build=$(cd "$1" && pwd)
root=$(cd "$2" && pwd)
passed=0
failed=0

work=$(mktemp -d "${TMPDIR:-/tmp}/canopy_embed.XXXXXX") || exit 2
trap 'rm -rf "$work"' EXIT
prefix=$work/prefix

pass() { passed=$((passed + 1)); echo "ok    $1"; }
fail() { failed=$((failed + 1)); echo "FAIL  $1${2:+: $2}"; }

# check_run NAME PROGRAM: PROGRAM exits 0 and prints a header and 3 rows.
check_run() {
    local name=$1 prog=$2 out rc
    out=$("$prog" 2>"$work/stderr")
    rc=$?
    if [ "$rc" -ne 0 ]; then
        fail "$name" "exit status $rc: $(cat "$work/stderr")"
    elif [ "$(printf '%s\n' "$out" | grep -cv '^#')" -ne 3 ]; then
        fail "$name" "expected 3 rows, got: $out"
    else
        pass "$name"
    fi
}

if ! cmake --install "$build" --prefix "$prefix" >"$work/install.log" 2>&1; then
    fail install_should_succeed "$(tail -5 "$work/install.log")"
    echo "$passed passed, $failed failed"
    exit 1
fi
pcfile=$(find "$prefix" -name canopy.pc | head -n 1)
config=$(find "$prefix" -name canopyConfig.cmake | head -n 1)
missing=""
for f in "$prefix/include/canopy.h" "$prefix/bin/canopy" "$pcfile" "$config"; do
    [ -n "$f" ] && [ -e "$f" ] || missing="$missing ${f:-?}"
done
ls "$prefix"/lib*/libcanopy.so >/dev/null 2>&1 || ls "$prefix"/lib/*/libcanopy.so >/dev/null 2>&1 ||
    missing="$missing libcanopy.so"
ls "$prefix"/lib*/libcanopy.a >/dev/null 2>&1 || ls "$prefix"/lib/*/libcanopy.a >/dev/null 2>&1 ||
    missing="$missing libcanopy.a"
if [ -z "$missing" ]; then
    pass install_should_put_header_libraries_cli_package_and_pc_in_place
else
    fail install_should_put_header_libraries_cli_package_and_pc_in_place "missing:$missing"
fi

version=$(sed -n 's/^#define CANOPY_VERSION "\(.*\)"$/\1/p' "$root/include/canopy.h")
if [ "$(env -u LD_LIBRARY_PATH "$prefix/bin/canopy" --version 2>&1)" = "canopy $version" ]; then
    pass installed_cli_should_run_from_its_prefix
else
    fail installed_cli_should_run_from_its_prefix "$("$prefix/bin/canopy" --version 2>&1)"
fi

# ---- find_package(canopy) -----------------------------------------------------
for variant in shared static; do
    b=$work/cmake-$variant
    opt=-DEMBED_STATIC=OFF
    [ $variant = static ] && opt=-DEMBED_STATIC=ON
    if cmake -S "$root/examples/embed" -B "$b" -DCMAKE_PREFIX_PATH="$prefix" "$opt" \
        >"$b.log" 2>&1 && cmake --build "$b" >>"$b.log" 2>&1; then
        check_run "find_package_${variant}_build_should_run" "$b/embed"
    else
        fail "find_package_${variant}_build_should_run" "$(grep -m3 -iE 'error|not found' "$b.log")"
    fi
done
if [ -x "$work/cmake-static/embed" ] && ldd "$work/cmake-static/embed" | grep -q libcanopy; then
    fail find_package_static_build_should_not_need_libcanopy_so
fi

# ---- pkg-config ---------------------------------------------------------------
if ! command -v pkg-config >/dev/null 2>&1; then
    echo "skip  pkg-config builds: pkg-config not installed"
else
    export PKG_CONFIG_PATH=$(dirname "$pcfile")
    libdir=$(pkg-config --variable=libdir canopy)
    for variant in shared static; do
        d=$work/pc-$variant
        mkdir -p "$d"
        cp "$root/examples/embed/embed.c" "$root/examples/embed/Makefile" "$d/"
        static=
        [ $variant = static ] && static=STATIC=1
        if make -C "$d" $static >"$d.log" 2>&1; then
            LD_LIBRARY_PATH=$libdir${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH} \
                check_run "pkg_config_${variant}_build_should_run" "$d/embed"
        else
            fail "pkg_config_${variant}_build_should_run" "$(grep -m3 -iE 'error|undefined' "$d.log")"
        fi
    done
    if [ -x "$work/pc-static/embed" ] && ldd "$work/pc-static/embed" | grep -q libcanopy; then
        fail pkg_config_static_build_should_not_need_libcanopy_so
    fi
fi

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
