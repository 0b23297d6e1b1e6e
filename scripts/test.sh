#!/usr/bin/env bash
# The whole test suite: the product build (scripts/build.sh), every Rust unit and
# integration test of the workspace (including the in-process C-ABI tests of both FMU
# libraries) in the same target directory, then the fmpy-driven Python tests in tests/.
# Those install smartbeam into a temporary prefix first (scripts/install.sh, from
# tests/conftest.py), so the FMUs under test are the ones the installed tool packages.
# A lint phase checks what the README promises of the code: rustfmt's layout, clippy
# with every warning an error, and rustdoc without warnings (broken links, bare URLs),
# through the same toolchain and target directory as the build.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
smartbeam_requirements "$SMARTBEAM_ROOT/scripts/requirements.txt"
# tests/test_win64.py runs the Windows DLLs under wine64 (Debian's wine64 package);
# the building tests run openseespy, which needs the system's BLAS and LAPACK.
smartbeam_system_packages wine wine64
smartbeam_openseespy_libraries
cd "$SMARTBEAM_ROOT"
t0=$SECONDS
phase() { echo "[test] $1 ($((SECONDS - t0)) s so far)" >&2; }
phase "build (smartbeam, both FMU libraries, the Python package: one dependency graph)"
smartbeam_build
phase "cargo test --workspace"
smartbeam_cargo test --workspace --no-fail-fast
phase "lint (cargo fmt --check, clippy -D warnings, rustdoc -D warnings)"
cargo fmt --all --check
smartbeam_cargo clippy --workspace --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" smartbeam_cargo doc --no-deps --workspace
phase "pytest (install; fmpy-driven FMU, co-simulation and demo tests)"
python -m pytest -q tests
phase "done"
