#!/usr/bin/env bash
# Builds an optimised SUNDIALS (CVODE, KINSOL and what they need: the serial
# N_Vector, dense and band matrices and linear solvers, the fixed-point and
# Newton nonlinear solvers) from Debian's own source package into PREFIX, so
# that canopy can be built against it with
#
#   cmake -S . -B build-sundials-opt -DCMAKE_PREFIX_PATH=PREFIX
#
# (canopy's CMakeLists.txt finds SUNDIALS with find_package(SUNDIALS), which
# searches CMAKE_PREFIX_PATH first; the build tree's RPATH then points at
# PREFIX/lib). Nothing is vendored: the source is `apt-get source sundials`,
# Debian's 6.4.1 with Debian's patches, the same version as libsundials-dev.
#
# Why: Debian's debian/rules passes -DCMAKE_C_FLAGS=-fcommon, which replaces
# dpkg's -O2, so the packaged libraries are built without optimisation
# (issue #13). This build uses -DCMAKE_BUILD_TYPE=Release (-O3 -DNDEBUG).
#
# Needs root (or sudo) for apt: it installs dpkg-dev (dpkg-source unpacks
# the source package), cmake and build-essential if missing, and, if no
# deb-src line is configured, adds /etc/apt/sources.list.d/canopy-deb-src.sources
# (deb-src of the Debian 12 main archive, deb822 format) and runs apt-get
# update. The download and the build go to a temporary directory, removed at
# the end. About 30 s on 2 cores.
#
# usage: .ci/sundials-source.sh PREFIX
set -euo pipefail
if [ $# -ne 1 ]; then
    echo "usage: $0 PREFIX" >&2
    exit 1
fi
mkdir -p "$1"
prefix=$(cd "$1" && pwd)
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"

missing=()
for p in dpkg-dev cmake build-essential; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends \
        "${missing[@]}" >/dev/null
fi

# deb-src: one-line (sources.list) or deb822 (*.sources) form.
if ! grep -rqsE '^[[:space:]]*deb-src[[:space:]]|^Types:.*deb-src' \
    /etc/apt/sources.list /etc/apt/sources.list.d/; then
    echo "adding /etc/apt/sources.list.d/canopy-deb-src.sources (deb-src, Debian 12 main)" >&2
    $SUDO tee /etc/apt/sources.list.d/canopy-deb-src.sources >/dev/null <<'EOF'
# Added by canopy's .ci/sundials-source.sh: source packages (apt-get source).
Types: deb-src
URIs: http://deb.debian.org/debian
Suites: bookworm bookworm-updates
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
EOF
    $SUDO apt-get update -qq
fi

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
log=$work/build.log
quiet() { "$@" >>"$log" 2>&1 || { tail -30 "$log" >&2; exit 1; }; }
cd "$work"
# As root, apt warns that the download is unsandboxed; harmless here.
apt-get source -qq sundials 2>&1 | grep -v -i 'unsandboxed' >&2 || true
src=$(find . -maxdepth 1 -type d -name 'sundials-*' | head -1)
if [ -z "$src" ]; then
    echo "$0: apt-get source sundials gave no source tree" >&2
    exit 1
fi
echo "building $src into $prefix" >&2
quiet cmake -S "$src" -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX="$prefix" \
    -DCMAKE_INSTALL_LIBDIR=lib \
    -DBUILD_CVODE=ON -DBUILD_KINSOL=ON -DBUILD_ARKODE=OFF -DBUILD_CVODES=OFF \
    -DBUILD_IDA=OFF -DBUILD_IDAS=OFF -DBUILD_SHARED_LIBS=ON -DBUILD_STATIC_LIBS=ON \
    -DBUILD_FORTRAN_MODULE_INTERFACE=OFF -DEXAMPLES_ENABLE_C=OFF -DEXAMPLES_ENABLE_CXX=OFF \
    -DEXAMPLES_INSTALL=OFF -DENABLE_MPI=OFF -DENABLE_OPENMP=OFF -DENABLE_PTHREAD=OFF \
    -DENABLE_LAPACK=OFF -DENABLE_KLU=OFF -DSUNDIALS_BUILD_WITH_MONITORING=OFF
quiet cmake --build build -j"$(nproc)"
quiet cmake --install build
echo "installed SUNDIALS $(basename "$src") (Release) in $prefix" >&2
