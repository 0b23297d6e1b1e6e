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
# What can overlap does, each background job's output shown when it ends: the test
# tools' set-up (the Python test stack, wine64, BLAS/LAPACK: downloads and unpacking)
# beside the build; then pytest beside the Rust tests followed by the lint
# (compilation). pytest runs its test files on one worker process per logical core
# (pytest-xdist; a file's tests stay together in one worker, so its module fixtures are
# made once): a test mostly waits on one child process, and the workers fill the cores
# the Rust side leaves idle between its multi-threaded stretches. pip and apt-get take
# locks (scripts/env.sh), so the set-up never runs one of them at the same time as the
# build does; cargo's own lock on the target directory orders the compilations, and it
# is free while tests run.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$SMARTBEAM_ROOT"
t0=$SECONDS
phase() { echo "[test] $1 ($((SECONDS - t0)) s so far)" >&2; }
logs="$SMARTBEAM_ROOT/target/test-logs"
mkdir -p "$logs"

# Waits for the background job PID named NAME and returns its status; shows its log LOG
# in full when it failed, else only its own messages, warnings and the test binaries'
# tallies.
finish() { # NAME PID LOG
    local status=0
    wait "$2" || status=$?
    if [ "$status" != 0 ]; then
        echo "[test] $1 FAILED (exit status $status); its log ($3):" >&2
        cat "$3" >&2
    else
        grep -E '^\[|^(warning|error)|^test result:' "$3" >&2 || true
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

phase "the tests' installed tool, into a temporary prefix"
prefix="$(mktemp -d "${TMPDIR:-/tmp}/smartbeam-test-prefix-XXXXXX")"
trap 'rm -rf "$prefix"' EXIT
bash scripts/install.sh "$prefix" 2>"$logs/install.log" || {
    cat "$logs/install.log" >&2
    exit 1
}
# What cargo test compiles beyond the build (the examples), before the two cargo jobs
# below meet at the lock.
smartbeam_cargo test --workspace --no-run 2>"$logs/test-build.log" || {
    cat "$logs/test-build.log" >&2
    exit 1
}

phase "pytest (fmpy-driven FMU, co-simulation and demo tests); beside it cargo test --workspace, then the lint (cargo fmt --check, clippy -D warnings, rustdoc -D warnings)"
rust_checks() {
    local status=0
    echo "[test] cargo test --workspace" >&2
    smartbeam_cargo test --workspace --no-fail-fast || status=$?
    echo "[test] the lint" >&2
    cargo fmt --all --check || status=$?
    smartbeam_cargo clippy --workspace --all-targets -- -D warnings || status=$?
    RUSTDOCFLAGS="-D warnings" smartbeam_cargo doc --no-deps --workspace || status=$?
    return "$status"
}
rust_checks >"$logs/rust.log" 2>&1 &
rust_pid=$!
pytest_status=0
SMARTBEAM_TEST_PREFIX="$prefix" python -m pytest -q --numprocesses logical --dist loadfile tests ||
    pytest_status=$?
rust_status=0
finish "cargo test and the lint" "$rust_pid" "$logs/rust.log" || rust_status=$?
[ "$pytest_status" = 0 ] || exit "$pytest_status"
[ "$rust_status" = 0 ] || exit "$rust_status"
phase "done"
