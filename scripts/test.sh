#!/usr/bin/env bash
# The whole test suite: the product build (scripts/build.sh) together with every Rust
# test target of the workspace, in one dependency graph and target directory; the Rust
# unit and integration tests (including the in-process C-ABI tests of both FMU
# libraries); then the fmpy-driven Python tests in tests/ against the tool installed by
# scripts/install.sh into a temporary prefix, so the FMUs under test are the ones the
# installed tool packages. A lint phase checks what the README promises of the code:
# rustfmt's layout, clippy with every warning an error, and rustdoc without warnings
# (broken links, bare URLs), through the same toolchain and target directory.
#
# Two pairs run side by side, each pair's second half in a background process whose
# output is shown when it ends: the test tools' set-up (the Python test stack, wine64,
# BLAS/LAPACK: downloads and unpacking) beside the build, and the lint (compilation)
# beside pytest (mostly one core). pip and apt-get take locks (scripts/env.sh), so the
# set-up never runs one of them at the same time as the build does.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$SMARTBEAM_ROOT"
t0=$SECONDS
phase() { echo "[test] $1 ($((SECONDS - t0)) s so far)" >&2; }
logs="$SMARTBEAM_ROOT/target/test-logs"
mkdir -p "$logs"

# Waits for the background job PID named NAME and returns its status; shows its log LOG
# in full when it failed, else only its own messages and warnings.
finish() { # NAME PID LOG
    local status=0
    wait "$2" || status=$?
    if [ "$status" != 0 ]; then
        echo "[test] $1 FAILED (exit status $status); its log ($3):" >&2
        cat "$3" >&2
    else
        grep -E '^\[|^(warning|error)' "$3" >&2 || true
    fi
    return "$status"
}

# What only the tests need: the Python test stack; wine64 for tests/test_win64.py (the
# Windows DLLs under wine); the system's BLAS and LAPACK for openseespy (the building
# tests).
test_setup() {
    smartbeam_requirements "$SMARTBEAM_ROOT/scripts/requirements.txt"
    smartbeam_system_packages wine wine64
    smartbeam_openseespy_libraries
}

phase "build (smartbeam, both FMU libraries, the Python package and every Rust test target: one dependency graph), the test tools' set-up beside it"
test_setup >"$logs/setup.log" 2>&1 &
setup=$!
build_status=0
smartbeam_build --lib --bins --tests || build_status=$?
finish "set-up of the test tools" "$setup" "$logs/setup.log"
[ "$build_status" = 0 ] || exit "$build_status"

phase "cargo test --workspace"
smartbeam_cargo test --workspace --no-fail-fast

phase "pytest (fmpy-driven FMU, co-simulation and demo tests), the lint (cargo fmt --check, clippy -D warnings, rustdoc -D warnings) beside it"
# The tests' installed tool, installed here before the lint takes cargo's lock.
prefix="$(mktemp -d "${TMPDIR:-/tmp}/smartbeam-test-prefix-XXXXXX")"
trap 'rm -rf "$prefix"' EXIT
bash scripts/install.sh "$prefix" 2>"$logs/install.log" || {
    cat "$logs/install.log" >&2
    exit 1
}
lint() {
    cargo fmt --all --check
    smartbeam_cargo clippy --workspace --all-targets -- -D warnings
    RUSTDOCFLAGS="-D warnings" smartbeam_cargo doc --no-deps --workspace
}
lint >"$logs/lint.log" 2>&1 &
lint_pid=$!
pytest_status=0
SMARTBEAM_TEST_PREFIX="$prefix" python -m pytest -q tests || pytest_status=$?
lint_status=0
finish "lint" "$lint_pid" "$logs/lint.log" || lint_status=$?
[ "$pytest_status" = 0 ] || exit "$pytest_status"
[ "$lint_status" = 0 ] || exit "$lint_status"
phase "done"
