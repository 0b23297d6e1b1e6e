# shellcheck shell=bash
# Project-local environment, sourced by scripts/demo.sh and scripts/test.sh.
#
# On a fresh Linux machine with only Rust and Python 3 this creates `.venv/`
# (fmpy, numpy, scipy, pytest, python-control/slycot for the benchmark,
# matplotlib for the example) and provides libclang for `fmi-sys`'s bindgen
# build script through the PyPI `libclang` wheel (no root, no system package).
# It is idempotent: a second run only checks a stamp file.
set -euo pipefail
SMARTBEAM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export SMARTBEAM_ROOT
VENV="$SMARTBEAM_ROOT/.venv"
REQ="$SMARTBEAM_ROOT/scripts/requirements.txt"
STAMP="$VENV/.smartbeam-requirements"
if [ ! -x "$VENV/bin/python" ]; then
    echo "[setup] creating Python venv in $VENV" >&2
    python3 -m venv "$VENV"
fi
if [ ! -f "$STAMP" ] || ! cmp -s "$REQ" "$STAMP"; then
    echo "[setup] installing Python packages from scripts/requirements.txt" >&2
    "$VENV/bin/python" -m pip install --quiet --upgrade pip >&2
    "$VENV/bin/python" -m pip install --quiet -r "$REQ" >&2
    cp "$REQ" "$STAMP"
fi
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
