# shellcheck shell=bash
# Project-local environment, sourced by scripts/demo.sh, install.sh and test.sh.
#
# On a fresh Linux machine with only Rust and Python 3 this creates `.venv/` and installs
# what the build needs (scripts/requirements-build.txt): libclang for `fmi-sys`'s bindgen
# build step (the PyPI `libclang` wheel: no root, no system package), and zig with
# cargo-zigbuild (PyPI wheels) to link the FMU libraries against an old glibc. Scripts
# that need more (the test stack) call `smartbeam_requirements FILE`. It is idempotent:
# a second run only compares stamp files. Then it defines the one build (build.sh).
set -euo pipefail
SMARTBEAM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export SMARTBEAM_ROOT
# smartbeam_system_packages CMD PACKAGE... (Debian packages for a missing command) and
# the locks of pip and apt-get.
# shellcheck source=scripts/system-packages.sh
source "$SMARTBEAM_ROOT/scripts/system-packages.sh"
VENV="$SMARTBEAM_ROOT/.venv"
if [ ! -x "$VENV/bin/python" ]; then
    echo "[setup] creating Python venv in $VENV" >&2
    python3 -m venv "$VENV"
fi

# `pip install ARGS...` into the venv, one at a time.
smartbeam_pip_install() {
    smartbeam_locked "$VENV/.pip-lock" "$VENV/bin/python" -m pip install --quiet \
        --disable-pip-version-check "$@" >&2
}

# Installs a requirements file into the venv unless the same file was installed before.
smartbeam_requirements() {
    local req="$1" stamp
    stamp="$VENV/.smartbeam-$(basename "$req")"
    if [ ! -f "$stamp" ] || ! cmp -s "$req" "$stamp"; then
        echo "[setup] installing Python packages from scripts/$(basename "$req")" >&2
        smartbeam_pip_install -r "$req"
        cp "$req" "$stamp"
    fi
}

smartbeam_requirements "$SMARTBEAM_ROOT/scripts/requirements-build.txt"

# openseespy (the building example and its tests) loads the system's BLAS and LAPACK
# (libblas.so.3, liblapack.so.3): installs Debian's libblas3/liblapack3 when the dynamic
# linker does not know them yet (as root); without root it says what to install. Only
# the commands that run openseespy call it (scripts/test.sh).
smartbeam_openseespy_libraries() {
    local libs
    libs="$(PATH="$PATH:/sbin:/usr/sbin" ldconfig -p)"
    if grep -q 'libblas\.so\.3 ' <<<"$libs" && grep -q 'liblapack\.so\.3 ' <<<"$libs"; then
        return 0
    fi
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "[setup] installing libblas3 liblapack3 for openseespy" >&2
        smartbeam_apt_install libblas3 liblapack3 && return 0
    fi
    echo "[setup] openseespy needs BLAS and LAPACK: install, as root, apt-get install libblas3 liblapack3" >&2
    return 1
}

# libclang for bindgen (fmi-sys): the shared object shipped inside the wheel.
if [ -z "${LIBCLANG_PATH:-}" ]; then
    LIBCLANG_PATH="$("$VENV/bin/python" -c 'import clang, os; print(os.path.join(os.path.dirname(clang.__file__), "native"))')"
    export LIBCLANG_PATH
fi
# The wheel ships libclang without clang's resource headers (stddef.h); gcc's serve.
if [ -z "${BINDGEN_EXTRA_CLANG_ARGS:-}" ] && command -v gcc >/dev/null 2>&1; then
    BINDGEN_EXTRA_CLANG_ARGS="-I$(gcc -print-file-name=include)"
    export BINDGEN_EXTRA_CLANG_ARGS
fi
export PATH="$VENV/bin:$PATH"
export VIRTUAL_ENV="$VENV"
# shellcheck source=scripts/build.sh
source "$SMARTBEAM_ROOT/scripts/build.sh"
