#!/usr/bin/env bash
# Provision an Ipopt AMPL executable for pyomo_robocop and install it as
# VENV/bin/ipopt (Pyomo's SolverFactory('ipopt') runs it on .nl files).
# Every driver this script compiles (recipes 2 and 3) publishes Ipopt's
# barrier parameter to the AMPL function library VENV/bin/robocop_asl.so,
# built with it from scripts/ipopt_driver/ (pyomo_robocop/solve/in_run.py),
# and comes with the persistent driver VENV/bin/robocop-ipopt-server (the
# same Ipopt, reading a .nl once and re-solving it for new values:
# pyomo_robocop/solve/server.py).
#
# Usage: scripts/provision_ipopt.sh VENV_DIR
#        scripts/provision_ipopt.sh --source-only   (only unpack the driver source, print its path)
#
# Policy, in order:
#   1. $ROBOCOP_IPOPT, a working VENV/bin/ipopt (with robocop_asl.so beside
#      it, unless it is a link to a system ipopt), or an ipopt on PATH
#      (outside VENV/bin) is used as it is: report it and stop.
#   2. On Debian 12 (bookworm) or 13 (trixie), unless
#      ROBOCOP_IPOPT_RECIPE=driver: build Ipopt 3.11.9 whole from Debian's
#      coinor-ipopt source (bookworm), static, against a sequential MUMPS
#      built from Debian's mumps source (trixie, 5.7.x), and link the AMPL
#      driver statically against both.  Ipopt's source gets
#      scripts/ipopt_driver/ipopt-3.11.9-timers.patch (its detailed timers
#      only when printed) and ipopt-3.11.9-mumps-keep-analysis.patch (MUMPS's
#      analysis kept across re-optimisations of one structure), MUMPS
#      -DNO_SAVE_RESTORE (issue 18).  Sequential MUMPS: a solver process
#      starts in a few ms (a trajectory optimisation may start it many
#      times).  MUMPS 5.7 rather than bookworm's 5.5.1: on the same .nl files
#      Ipopt's own CPU time is 2.2-4.4x lower (5.5.1 factorises these banded
#      KKT systems as many tiny fronts; benchmarks/perf_summary.py measures
#      it).  Costs ~5 min of compiling once per machine: the executable is
#      kept in a cache outside the clone (ROBOCOP_CACHE_DIR, default
#      ~/.cache/pyomo-robocop), which later clones and venvs reuse.
#   3. With ROBOCOP_IPOPT_RECIPE=driver (or if recipe 2 fails), on bookworm:
#      compile only Ipopt's AMPL driver from the same source against the
#      system's coinor-libipopt-dev (MUMPS 5.5.1).  On trixie: its
#      coinor-ipopt 3.14 uses parallel MUMPS, whose OpenMPI initialisation
#      costs ~180 ms per process, so build the same driver against Debian
#      12's libipopt, fetched as .debs with a private apt configuration and
#      unpacked into a private prefix; only the libraries trixie lacks are
#      taken from bookworm.  If that fails, install trixie's coinor-ipopt and
#      link /usr/bin/ipopt.
#   4. Elsewhere: apt-get install coinor-ipopt where apt exists, else fail
#      with instructions.
#
# A VENV/bin/ipopt of recipe 3 (linked to MUMPS 5.5) is replaced by recipe
# 2's unless ROBOCOP_IPOPT_RECIPE=driver or recipe 2 has failed on this
# machine before (REPO/.local/ipopt/full-recipe-failed; delete it to retry).
#
# Downloads and build artefacts live in REPO/.local/ipopt/ (git-ignored).
set -euo pipefail

log() { printf '[ipopt] %s\n' "$*"; }
die() {
    printf '[ipopt] ERROR: %s\n' "$*" >&2
    printf '[ipopt] Install an Ipopt AMPL executable yourself (e.g. apt-get install coinor-ipopt,\n' >&2
    printf '[ipopt] conda install -c conda-forge ipopt, or a build from source) and point\n' >&2
    printf '[ipopt] ROBOCOP_IPOPT at it (or put it on PATH).\n' >&2
    exit 1
}

[[ $# -eq 1 ]] || { echo "usage: $0 VENV_DIR | --source-only" >&2; exit 2; }
if [[ $1 == --source-only ]]; then
    VENV_BIN='' TARGET=''  # only fetch the driver source (see below)
else
    mkdir -p "$1/bin"
    VENV_BIN=$(cd "$1/bin" && pwd -P)
    TARGET=$VENV_BIN/ipopt
fi
REPO_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd -P)
WORK=$REPO_ROOT/.local/ipopt
SRC=$WORK/src/coinor-ipopt   # unpacked Debian source of coinor-ipopt 3.11.9
AMPL_DRIVER_SRC=$SRC/Ipopt/src/Apps/AmplSolver
DRIVER_PATCH_DIR=$REPO_ROOT/scripts/ipopt_driver  # our TNLP subclass and AMPL function library
# recipe 2 applies these to Ipopt's source (patch_ipopt_source)
IPOPT_PATCHES=("$DRIVER_PATCH_DIR"/ipopt-3.11.9-timers.patch "$DRIVER_PATCH_DIR"/ipopt-3.11.9-mumps-keep-analysis.patch)
FUNCLIB=$VENV_BIN/robocop_asl.so                  # installed beside the executable
SERVER=robocop-ipopt-server                        # the persistent driver, installed beside it too
BUILD=$WORK/build
APTDIR=$WORK/apt             # private apt config/state for bookworm
PREFIX=$WORK/bookworm-root   # bookworm .debs unpacked here (trixie only)
MUMPS_SRC=$WORK/src/mumps    # upstream MUMPS tarball from Debian's mumps source (trixie)
FULL=$WORK/full              # recipe 2: MUMPS and Ipopt build trees
# What $BUILD/ipopt was made by ("full": recipe 2, "driver": recipe 3), and
# the mark that recipe 2 failed on this machine (then recipe 3 is kept).
RECIPE_STAMP=$BUILD/recipe
# A digest of the sources this script compiles besides Debian's (our driver files, function library and
# Ipopt patch): part of the cache key, and kept beside every driver it builds and installs, so that an
# edit of them rebuilds (the build of an older checkout is not reused, an installed one not kept).
patch_digest=$(cat "$DRIVER_PATCH_DIR"/robocop_tnlp.hpp "$DRIVER_PATCH_DIR"/robocop_delta.c \
    "$DRIVER_PATCH_DIR"/robocop_server.cpp "${IPOPT_PATCHES[@]}" | sha256sum | cut -c1-12)
DIGEST_STAMP=robocop-driver-digest  # in $BUILD and beside the installed executable
FULL_FAILED=$WORK/full-recipe-failed
RECIPE=${ROBOCOP_IPOPT_RECIPE:-full}
[[ $RECIPE == full || $RECIPE == driver ]] ||
    { echo "[ipopt] ROBOCOP_IPOPT_RECIPE must be 'full' or 'driver', not '$RECIPE'" >&2; exit 2; }
# Recipe 2's executable, per release; bump the revision when recipe 2 changes.
# (without a HOME, e.g. in some containers, it stays in the clone)
CACHE_ROOT=${ROBOCOP_CACHE_DIR:-${XDG_CACHE_HOME:-${HOME:-$WORK}/.cache}/pyomo-robocop}

# Print the "Ipopt X.Y.Z ..." line of executable $1, or fail.  3.11 knows
# only -v; 3.14 knows -v and --version.
ipopt_version() {
    local flag out
    for flag in -v --version; do
        out=$(timeout 30 "$1" "$flag" </dev/null 2>&1 || true)
        if grep -m1 -E '^Ipopt [0-9]' <<<"$out"; then return 0; fi
    done
    return 1
}

# Run "$@" in a subshell that stops at its first failing command, and set
# rc to its exit status.  (set -e is ignored in anything run as an `if` or
# `||` operand, so `build || fallback` would not stop a failing build.)
try() { set +e; (set -e; "$@"); rc=$?; set -e; }

as_root() {
    if [[ $EUID -eq 0 ]]; then "$@"
    elif command -v sudo >/dev/null; then sudo "$@"
    else echo "[ipopt] need root for: $*" >&2; return 1
    fi
}

# Update the system's package lists, once per run (a fresh machine may have
# none, and stale ones may name versions the mirror no longer has).
APT_UPDATED=
apt_update_once() {
    [[ -z $APT_UPDATED ]] || return 0
    log "apt-get update"
    as_root apt-get update -qq
    APT_UPDATED=1
}

# Install the Debian packages among "$@" that are not installed yet.
apt_install() {
    local p missing=()
    for p in "$@"; do
        dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'ok installed' || missing+=("$p")
    done
    [[ ${#missing[@]} -gt 0 ]] || return 0
    apt_update_once
    log "apt-get install ${missing[*]}"
    as_root env DEBIAN_FRONTEND=noninteractive \
        apt-get install -y -qq --no-install-recommends "${missing[@]}" >"$WORK/apt-install.log"
}

# apt-get with private sources, package lists and cache under $APTDIR, so
# the system's apt configuration is only read, never changed.  The system's
# dpkg status is kept: what is installed satisfies dependencies.
# APT::Sandbox::User=root: the private dirs are root-owned, and apt would
# otherwise warn and fall back to root anyway.  No translations: smaller lists.
private_apt() {
    apt-get -o Dir::Etc::SourceList=/dev/null \
        -o Acquire::Languages=none \
        -o Dir::Etc::SourceParts="$APTDIR/sources.list.d" \
        -o Dir::State::Lists="$APTDIR/lists" \
        -o Dir::Cache="$APTDIR/cache" \
        -o APT::Sandbox::User=root "$@"
}

# Set up the private sources: main with the line types "$@" (deb, deb-src;
# KIND:RELEASE for a release other than bookworm), checked against Debian's
# archive keyring (which holds bookworm's and trixie's keys on either); with
# --with-system, also copies of the system's own sources, so that apt can
# prefer the system's packages.  Then fetch the lists.
setup_private_apt() {
    local kind parts=$APTDIR/sources.list.d with_system=
    rm -rf "$parts"
    mkdir -p "$parts" "$APTDIR/lists/partial" "$APTDIR/cache/archives/partial"
    if [[ $1 == --with-system ]]; then
        shift
        with_system=" + the system's sources"
        [[ ! -f /etc/apt/sources.list ]] || cp /etc/apt/sources.list "$parts/system.list"
        find /etc/apt/sources.list.d -maxdepth 1 \( -name '*.list' -o -name '*.sources' \) \
            -exec cp -t "$parts" {} +
    fi
    for kind in "$@"; do
        [[ $kind == *:* ]] || kind+=:bookworm
        echo "${kind%%:*} [signed-by=/usr/share/keyrings/debian-archive-keyring.gpg] http://deb.debian.org/debian ${kind#*:} main"
    done >"$parts/robocop-bookworm.list"
    log "fetching private package lists (bookworm $*$with_system)"
    private_apt -qq update
}

# Download and unpack bookworm's coinor-ipopt source into $SRC; it provides
# the AMPL driver and a few headers libipopt-dev does not ship.  Needs the
# private deb-src list.
fetch_source() {
    log "downloading coinor-ipopt source from bookworm"
    rm -rf "$WORK/src"
    mkdir -p "$WORK/src"
    (cd "$WORK/src" && private_apt -qq source --download-only coinor-ipopt/bookworm >/dev/null)
    # --no-check: apt already verified the files against the signed Sources
    # index; the uploader's key (debian-keyring) is not needed for that.
    dpkg-source -q --no-check -x "$WORK"/src/coinor-ipopt_*.dsc "$SRC" >/dev/null
}

# Compile the AMPL driver (ampl_ipopt.cpp + AmplTNLP.cpp) into $BUILD/ipopt,
# and the AMPL function library $BUILD/robocop_asl.so.  The driver's TNLP is
# RobocopAmplTNLP (scripts/ipopt_driver/robocop_tnlp.hpp): AmplTNLP that, when
# ROBOCOP_DELTA_RULE is set, keeps a relaxation value following Ipopt's
# barrier parameter and exports it as robocop_delta_value, which the
# library's AMPL function robocop_delta returns to the .nl expressions.
# $1: directory with the installed Ipopt 3.11 headers (or, for recipe 2, the
# build tree's config headers); the rest: extra linker flags.  The
# source-tree headers come after $1, so the installed headers, which match
# the library, win wherever both exist.  DRIVER_CPPFLAGS and DRIVER_LIBIPOPT
# (default -lipopt) adapt it to recipe 2's static library.
DRIVER_CPPFLAGS=()
DRIVER_LIBIPOPT=(-lipopt)
compile_driver() {
    local coin_inc=$1 ipopt_src=$SRC/Ipopt/src
    shift
    mkdir -p "$BUILD"
    # What Ipopt's configure would define (config.h is not installed), with
    # check and debug levels 0 as in Debian's libipopt build.
    cat >"$BUILD/robocop_ipopt_config.h" <<'EOF'
#define HAVE_CSTDDEF 1
#define HAVE_CSTRING 1
#define HAVE_CSTDIO 1
#define HAVE_CSTDARG 1
#define HAVE_CASSERT 1
#define COIN_IPOPT_CHECKLEVEL 0
#define COIN_IPOPT_VERBOSITY 0
EOF
    # ampl_ipopt.cpp with its one "new AmplTNLP(" made "new RobocopAmplTNLP("
    { echo '#include "robocop_tnlp.hpp"'; sed 's/new AmplTNLP(/new RobocopAmplTNLP(/' \
        "$AMPL_DRIVER_SRC/ampl_ipopt.cpp"; } >"$BUILD/ampl_ipopt_robocop.cpp"
    if [[ $(grep -c 'new RobocopAmplTNLP(' "$BUILD/ampl_ipopt_robocop.cpp") != 1 ]]; then
        echo "[ipopt] ampl_ipopt.cpp does not create its AmplTNLP in one place; cannot patch it" >&2
        return 1
    fi
    local cxx=(g++ -O2 "${DRIVER_CPPFLAGS[@]}" -include "$BUILD/robocop_ipopt_config.h"
        -I"$coin_inc" -I"$ipopt_src/Common" -I"$ipopt_src/LinAlg"
        -I"$ipopt_src/LinAlg/TMatrices" -I/usr/include/ampl-netlib-solvers
        -I"$AMPL_DRIVER_SRC" -I"$DRIVER_PATCH_DIR")
    log "compiling the AMPL driver and the persistent driver"
    "${cxx[@]}" -c "$AMPL_DRIVER_SRC/AmplTNLP.cpp" -o "$BUILD/AmplTNLP.o"
    "${cxx[@]}" "$BUILD/ampl_ipopt_robocop.cpp" "$BUILD/AmplTNLP.o" \
        -o "$BUILD/ipopt.new" "${DRIVER_LIBIPOPT[@]}" "$@" -lamplsolver -ldl \
        -Wl,--export-dynamic-symbol=robocop_delta_value
    # robocop-ipopt-server: reads a .nl once, then solves it again for new values sent over a pipe
    # (scripts/ipopt_driver/robocop_server.cpp, pyomo_robocop/solve/server.py)
    "${cxx[@]}" "$DRIVER_PATCH_DIR/robocop_server.cpp" "$BUILD/AmplTNLP.o" \
        -o "$BUILD/$SERVER.new" "${DRIVER_LIBIPOPT[@]}" "$@" -lamplsolver -ldl
    gcc -O2 -fPIC -shared -I/usr/include/ampl-netlib-solvers "$DRIVER_PATCH_DIR/robocop_delta.c" \
        -o "$BUILD/robocop_asl.so.new" -lm
    mv "$BUILD/robocop_asl.so.new" "$BUILD/robocop_asl.so"
    if ldd "$BUILD/ipopt.new" "$BUILD/$SERVER.new" | grep 'not found'; then
        echo "[ipopt] the driver has unresolved libraries" >&2
        return 1
    fi
    ipopt_version "$BUILD/ipopt.new" >/dev/null
    mv "$BUILD/$SERVER.new" "$BUILD/$SERVER"
    mv "$BUILD/ipopt.new" "$BUILD/ipopt"
    echo "$patch_digest" >"$BUILD/$DIGEST_STAMP"
}

# Download trixie's mumps source and unpack its upstream tarball into
# $MUMPS_SRC/MUMPS_x.y.z.  Only the upstream tarball is used (Debian's patches
# make its shared libraries and MPI variants); apt checks it against the
# signed Sources index, and so does sha256sum here in case apt stops at a
# later file of the source package.  Needs the private deb-src:trixie list.
fetch_mumps_source() {
    local name hash
    log "downloading mumps source from trixie"
    rm -rf "$MUMPS_SRC"
    mkdir -p "$MUMPS_SRC"
    read -r name hash < <(private_apt --print-uris source mumps/trixie |
        awk '$2 ~ /\.orig\.tar\.gz$/ {print $2, $4}')
    [[ -n ${name:-} && $hash == SHA256:* ]] || { echo "[ipopt] no mumps source in trixie" >&2; return 1; }
    (cd "$MUMPS_SRC" && private_apt -qq source --download-only mumps/trixie >/dev/null 2>&1) || true
    echo "${hash#SHA256:}  $MUMPS_SRC/$name" | sha256sum -c --quiet -
    tar -xzf "$MUMPS_SRC/$name" -C "$MUMPS_SRC"
}

# Build MUMPS's sequential double-precision static libraries (with its fake
# MPI library libmpiseq and the PORD ordering; Ipopt's default ordering
# choice then picks AMF as with Debian's build) in the unpacked tree, whose
# path is set in MUMPS_DIR.
# Without METIS on purpose (issue 18): built with Debian's libmetis-dev
# (ORDERINGSF = -Dpord -Dmetis, -lmetis; Debian ships no libmetis.a, so the
# executable would need libmetis5 at run time), METIS ordered the chain of
# masses no faster than AMD, PORD or QAMD, which every MUMPS has, and it
# took the quadrotor reference from 21 to 43 iterations.  What costs time is
# MUMPS's automatic choice, AMF, on wide element blocks: for those the
# package passes mumps_pivot_order 0 (AMD) (pyomo_robocop/solve/trajectory.py;
# benchmarks/factorisation.py, comparisons/results/factorisation.md).
# -DNO_SAVE_RESTORE (MUMPS's INSTALL): without the save/restore feature
# (JOB=7/8, which Ipopt never calls), MUMPS does not walk its whole
# structure after every call to size a saved copy -- ~6 % of a small
# re-solve, as every back-solve is a call (issue 18).
build_mumps() {
    MUMPS_DIR=$(find "$MUMPS_SRC" -mindepth 1 -maxdepth 1 -type d -name 'MUMPS_*' | head -1)
    [[ -n $MUMPS_DIR ]] || return 1
    cat >"$MUMPS_DIR/Makefile.inc" <<'EOF'
# written by pyomo_robocop's scripts/provision_ipopt.sh: sequential, static, -fPIC
# MUMPS appends file names directly to OUTC, OUTF and AR: keep their trailing space
LPORDDIR = $(topdir)/PORD/lib/
IPORD = -I$(topdir)/PORD/include/
LPORD = -L$(LPORDDIR) -lpord$(PLAT)
ORDERINGSF = -Dpord
ORDERINGSC = $(ORDERINGSF)
LORDERINGS = $(LPORD)
IORDERINGSF =
IORDERINGSC = $(IPORD)
PLAT =
LIBEXT = .a
LIBEXT_SHARED = .so
OUTC = -o $(no_space)
OUTF = -o $(no_space)
RM = /bin/rm -f
CC = gcc
FC = gfortran
FL = gfortran
AR = ar vr $(no_space)
RANLIB = ranlib
LAPACK = -l:liblapack.so.3
LIBBLAS = -l:libblas.so.3
SCALAP =
INCPAR =
LIBPAR =
INCSEQ = -I$(topdir)/libseq
LIBSEQ = $(LAPACK) -L$(topdir)/libseq -lmpiseq$(PLAT)
LIBOTHERS = -lpthread
CDEFS = -DAdd_
OPTF = -O2 -fPIC -fallow-argument-mismatch -DNO_SAVE_RESTORE
OPTL = -O2
OPTC = -O2 -fPIC -DNO_SAVE_RESTORE
INCS = $(INCSEQ)
LIBS = $(LIBSEQ)
LIBSEQNEEDED = libseqneeded
EOF
    log "compiling MUMPS ($(basename "$MUMPS_DIR"), sequential; ~2 min)"
    make -C "$MUMPS_DIR" prerequisites >"$FULL/mumps-build.log" 2>&1
    make -C "$MUMPS_DIR/src" -j"$(nproc)" d >>"$FULL/mumps-build.log" 2>&1
}

# Apply $IPOPT_PATCHES to the unpacked source $SRC once each (the source is
# kept for later builds).
# - ipopt-3.11.9-timers.patch makes Ipopt's detailed timers, each of whose
#   starts and ends costs two getrusage system calls (many per iteration),
#   run only with print_timing_statistics yes, as 3.14 does with
#   timing_statistics; the overall and function-evaluation clocks that the
#   "Total CPU secs" lines print stay on.
# - ipopt-3.11.9-mumps-keep-analysis.patch adds the option
#   mumps_keep_analysis (default no): a re-optimization whose KKT matrix has
#   the structure of the last one analysed skips MUMPS's analysis, as the
#   iterations of one optimization do (a Resolver's warm re-solves set it).
# Recipe 3 links Debian's libipopt and its installed headers, which take
# precedence: it stays unpatched.
patch_ipopt_source() {
    local one
    for one in "${IPOPT_PATCHES[@]}"; do
        if patch -d "$SRC" -p1 -R --dry-run -s -f <"$one" >/dev/null 2>&1; then
            continue  # applied before
        fi
        log "patching Ipopt's source ($(basename "$one"))"
        patch -d "$SRC" -p1 -s -f --no-backup-if-mismatch <"$one"
    done
}

# Recipe 2: MUMPS from trixie's source, Ipopt 3.11.9 (library and AMPL
# driver) from bookworm's coinor-ipopt source, all static except the
# system's BLAS/LAPACK, gfortran and ASL runtime libraries.
build_full() {
    local ipopt_build=$FULL/ipopt-build
    apt_install g++ gfortran make dpkg-dev patch libamplsolver-dev libblas3 liblapack3
    setup_private_apt deb-src deb-src:trixie
    if [[ ! -f $AMPL_DRIVER_SRC/ampl_ipopt.cpp ]]; then fetch_source; fi
    patch_ipopt_source
    rm -rf "$FULL"
    mkdir -p "$ipopt_build"
    fetch_mumps_source
    build_mumps
    log "configuring Ipopt 3.11.9 (static) against $(basename "$MUMPS_DIR")"
    # --with-*-lib: configure makes no link test for a static library; the
    # driver's link below resolves them
    (cd "$ipopt_build" && "$SRC/configure" --disable-shared --enable-static --disable-pkg-config \
        --prefix="$FULL/unused-prefix" \
        CXXFLAGS="-O2 -DNDEBUG" CFLAGS="-O2" FFLAGS="-O2" CPPFLAGS="-I$MUMPS_DIR/libseq -DHAVE_CSTDDEF" \
        --with-mumps-incdir="$MUMPS_DIR/include" \
        --with-mumps-lib="-L$MUMPS_DIR/lib -ldmumps -lmumps_common -lpord -L$MUMPS_DIR/libseq -lmpiseq" \
        --with-blas-lib=-lblas --with-lapack-lib=-llapack) >"$FULL/ipopt-configure.log" 2>&1
    log "compiling Ipopt 3.11.9 (~3 min)"
    make -C "$ipopt_build/Ipopt" -j"$(nproc)" >"$FULL/ipopt-build.log" 2>&1
    DRIVER_CPPFLAGS=(-DHAVE_CONFIG_H -I"$SRC/Ipopt/src/Interfaces" -I"$SRC/Ipopt/src/Algorithm")
    DRIVER_LIBIPOPT=("$ipopt_build/Ipopt/src/Interfaces/.libs/libipopt.a")
    compile_driver "$ipopt_build/Ipopt/src/Common" \
        -L"$MUMPS_DIR/lib" -ldmumps -lmumps_common -lpord -L"$MUMPS_DIR/libseq" -lmpiseq \
        -l:liblapack.so.3 -l:libblas.so.3 -lgfortran -lpthread
    echo full >"$RECIPE_STAMP"
}

# Copy the built driver to $TARGET.  rm first: $TARGET may be a symlink to a
# system ipopt, which must not be overwritten.
install_driver() {
    rm -f "$TARGET"
    install -m 755 "$BUILD/ipopt" "$TARGET"
    install -m 755 "$BUILD/$SERVER" "$VENV_BIN/$SERVER"
    install -m 644 "$BUILD/robocop_asl.so" "$FUNCLIB"
    cp "$BUILD/$DIGEST_STAMP" "$VENV_BIN/$DIGEST_STAMP"
}

# Copy recipe 2's executable from the cache into $BUILD if it runs here
# (its shared libraries are system packages; install them if missing).
reuse_cached() {
    [[ -x $CACHED && -f ${CACHED%/*}/robocop_asl.so && -x ${CACHED%/*}/$SERVER ]] || return 1
    apt_install libblas3 liblapack3 libgfortran5 libamplsolver0 || return 1
    ipopt_version "$CACHED" >/dev/null || return 1
    mkdir -p "$BUILD"
    cp "$CACHED" "$BUILD/ipopt"
    cp "${CACHED%/*}/$SERVER" "$BUILD/$SERVER"
    cp "${CACHED%/*}/robocop_asl.so" "$BUILD/robocop_asl.so"
    echo "$patch_digest" >"$BUILD/$DIGEST_STAMP"  # the cache's key holds it
    echo full >"$RECIPE_STAMP"
}

build_bookworm() {
    apt_install g++ dpkg-dev coinor-libipopt-dev libamplsolver-dev
    # The source is kept in .local/ipopt: a new venv needs only a compile.
    if [[ ! -f $AMPL_DRIVER_SRC/ampl_ipopt.cpp ]]; then
        setup_private_apt deb-src
        fetch_source
    fi
    compile_driver /usr/include/coin
    echo driver >"$RECIPE_STAMP"
    install_driver
}

# The system's candidate version of package $1 (empty or "(none)" if none).
system_candidate() {
    apt-cache policy "$1" 2>/dev/null | awk '/Candidate:/ {print $2}'
}

build_trixie_with_bookworm_libs() {
    local p version pkg from_system=() from_bookworm=() libdirs rpath
    # Fresh system lists, to compare with the private ones below.
    apt_update_once
    # trixie's libamplsolver0 is the same ASL snapshot (same soname) as bookworm's.
    apt_install g++ dpkg-dev libamplsolver-dev
    setup_private_apt --with-system deb deb-src
    if [[ ! -f $AMPL_DRIVER_SRC/ampl_ipopt.cpp ]]; then fetch_source; fi

    # What running bookworm's libipopt.so.1 needs beyond what is installed.
    # The private sources hold trixie and bookworm, and apt prefers the higher
    # (trixie's) version, so it picks bookworm's packages only where trixie
    # lacks them (libipopt itself, MUMPS 5.5) or has no version that fits.
    # Install the trixie ones on the system; unpack the bookworm ones.
    while read -r p version; do
        if [[ $version == "$(system_candidate "$p")" ]]; then
            from_system+=("$p")
        else
            from_bookworm+=("$p")
        fi
    done < <(private_apt -s install coinor-libipopt1v5/bookworm | awk '/^Inst / {sub(/^\(/, "", $3); print $2, $3}')
    [[ ${#from_system[@]} -eq 0 ]] || apt_install "${from_system[@]}"
    log "taking from bookworm: ${from_bookworm[*]} (+ coinor-libipopt-dev headers)"

    rm -rf "$PREFIX" "$WORK/debs"
    mkdir -p "$PREFIX" "$WORK/debs"
    # /bookworm pins the release: a newer trixie -dev package may be installed.
    (cd "$WORK/debs" && private_apt -qq download \
        "${from_bookworm[@]/%//bookworm}" coinor-libipopt-dev/bookworm)
    for pkg in "$WORK"/debs/*.deb; do dpkg -x "$pkg" "$PREFIX"; done

    # DT_RPATH (not RUNPATH) so that libipopt's own dependencies (MUMPS 5.5)
    # are also found in the prefix; the prefix holds nothing trixie has, so
    # glibc, libstdc++, BLAS/LAPACK etc. still come from the system.
    libdirs=("$PREFIX/usr/lib" "$PREFIX/usr/lib/$(g++ -print-multiarch)")
    rpath=$(IFS=:; echo "${libdirs[*]}")
    compile_driver "$PREFIX/usr/include/coin" "${libdirs[@]/#/-L}" \
        -Wl,--disable-new-dtags -Wl,-rpath,"$rpath"
    echo driver >"$RECIPE_STAMP"
    install_driver
}

install_system_coinor_ipopt() {
    apt_install coinor-ipopt
    rm -f "$TARGET" "$VENV_BIN/$SERVER"  # no persistent driver for a system ipopt: the package uses files
    ln -s /usr/bin/ipopt "$TARGET"
}

# --- --source-only: unpack Debian's coinor-ipopt source into $SRC, print its path -----
# (an executable reused from the cache leaves no source in .local; benchmarks/ipopt314_driver.py needs it)
if [[ $1 == --source-only ]]; then
    mkdir -p "$WORK"
    if [[ ! -f $AMPL_DRIVER_SRC/ampl_ipopt.cpp ]]; then
        apt_install dpkg-dev
        setup_private_apt deb-src
        fetch_source
        rm -rf "$APTDIR"
    fi
    echo "$SRC"
    exit 0
fi

# --- 1. an ipopt that is already there wins ----------------------------------
if [[ -n ${ROBOCOP_IPOPT:-} ]]; then
    if exe=$(command -v "$ROBOCOP_IPOPT"); then
        log "using ROBOCOP_IPOPT=$exe ($(ipopt_version "$exe" || echo 'version unknown')); nothing to do"
        exit 0
    fi
    log "ROBOCOP_IPOPT=$ROBOCOP_IPOPT is not an executable; ignoring it"
fi
# Recipe 2 is asked for, a driver of recipe 3 (Debian's MUMPS 5.5) is
# installed, and recipe 2 has not failed here before.
full_recipe_pending() {
    [[ $RECIPE == full && ! -f $FULL_FAILED ]] &&
        [[ $(ldd "$TARGET" 2>/dev/null) == *libdmumps_seq-5.5* ]]
}
if [[ -x $TARGET ]] && version=$(ipopt_version "$TARGET"); then
    if full_recipe_pending; then
        log "$TARGET ($version) uses Debian 12's MUMPS 5.5; rebuilding with MUMPS 5.7 (recipe 2)"
    elif [[ ! -L $TARGET && ! ( -f $FUNCLIB && -x $VENV_BIN/$SERVER ) ]]; then
        # one of our builds from before the barrier-parameter callback or the persistent driver
        # (a symlink is a system ipopt)
        log "$TARGET ($version) has no $(basename "$FUNCLIB") or $SERVER beside it; rebuilding"
    elif [[ ! -L $TARGET && $(cat "$VENV_BIN/$DIGEST_STAMP" 2>/dev/null) != "$patch_digest" ]]; then
        log "$TARGET ($version) was built from other driver sources than scripts/ipopt_driver/; rebuilding"
    else
        log "$TARGET already works: $version"
        exit 0
    fi
fi
while read -r exe; do
    [[ $(cd "$(dirname "$exe")" && pwd -P) == "$VENV_BIN" ]] && continue
    log "using the ipopt on PATH: $exe ($(ipopt_version "$exe" || echo 'version unknown')); nothing to do"
    exit 0
done < <(type -aP ipopt || true)

# --- 2.-4. provision one ------------------------------------------------------
mkdir -p "$WORK"
# shellcheck source=/dev/null
codename=$(. /etc/os-release 2>/dev/null && echo "${ID:-}:${VERSION_CODENAME:-}")
log "provisioning ipopt for $codename into $TARGET"
want_full=
case $codename in
    debian:bookworm | debian:trixie)
        [[ $RECIPE != full || -f $FULL_FAILED ]] || want_full=1
        ;;
esac
CACHED=$CACHE_ROOT/ipopt-3.11.9-mumps5.7-${codename#*:}-r4-$patch_digest/ipopt
# a driver without a stamp predates recipe 2
if [[ -x $BUILD/ipopt && -f $BUILD/robocop_asl.so && -x $BUILD/$SERVER ]] && ipopt_version "$BUILD/ipopt" >/dev/null &&
    [[ $(cat "$BUILD/$DIGEST_STAMP" 2>/dev/null) == "$patch_digest" ]] &&
    [[ $(cat "$RECIPE_STAMP" 2>/dev/null || echo driver) == "$([[ -n $want_full ]] && echo full || echo driver)" ]]; then
    # Built earlier (for another venv) and still runs on this system.
    log "reusing the driver built earlier in $BUILD ($(cat "$RECIPE_STAMP" 2>/dev/null || echo 'recipe unknown'))"
    install_driver
elif [[ -n $want_full ]] && reuse_cached; then
    log "reusing recipe 2's executable from the cache $CACHED"
    install_driver
else
    rc=1
    if [[ -n $want_full ]]; then
        try build_full
        if [[ $rc -eq 0 ]]; then
            install_driver
            # the build trees (~150 MB) are not needed once the driver is linked
            rm -rf "$FULL"
            if mkdir -p "$(dirname "$CACHED")" && cp "$BUILD/robocop_asl.so" "${CACHED%/*}/robocop_asl.so" &&
                cp "$BUILD/$SERVER" "${CACHED%/*}/$SERVER" &&
                cp "$BUILD/ipopt" "$CACHED.new" && mv "$CACHED.new" "$CACHED"; then
                log "cached the executable as $CACHED"
            else
                log "could not write the cache $CACHED (not needed: $TARGET is installed)"
            fi
        else
            log "recipe 2 (MUMPS 5.7 + Ipopt 3.11.9 from source) failed (logs in $FULL); trying the driver-only build"
            touch "$FULL_FAILED"
        fi
    fi
    [[ $rc -eq 0 ]] || case $codename in
        debian:bookworm)
            try build_bookworm
            [[ $rc -eq 0 ]] || die "building the Ipopt 3.11 AMPL driver failed"
            ;;
        debian:trixie)
            try build_trixie_with_bookworm_libs
            if [[ $rc -ne 0 ]]; then
                log "fast build failed; falling back to trixie's coinor-ipopt (slower process start)"
                try install_system_coinor_ipopt
                [[ $rc -eq 0 ]] || die "apt-get install coinor-ipopt failed"
            fi
            ;;
        *)
            command -v apt-get >/dev/null || die "no recipe for $codename and no apt-get"
            try install_system_coinor_ipopt
            [[ $rc -eq 0 ]] || die "apt-get install coinor-ipopt failed"
            ;;
    esac
    # The private package lists and caches (100-300 MB) are needed only while building.
    rm -rf "$APTDIR"
fi

# --- smoke check -----------------------------------------------------------------
version=$(ipopt_version "$TARGET") || die "$TARGET does not run"
log "installed $TARGET: $version"
