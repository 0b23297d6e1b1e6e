#!/usr/bin/env bash
# The whole test suite: Rust unit/integration tests (including the in-process
# C-ABI tests of both FMUs), then the fmpy-driven Python tests in tests/.
#
# Everything runs in the release profile: the numerical tests (synthesis,
# mu, co-simulation) are 10-50x faster optimized, and the FMU libraries the
# Python tests load are release builds anyway, so the dependencies compile
# once for the whole suite.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$SMARTBEAM_ROOT"
t0=$SECONDS
phase() { echo "[test] $1 ($((SECONDS - t0)) s so far)" >&2; }
phase "cargo test --workspace"
cargo test --release --workspace
# The FMU crates' C-ABI tests need the exported symbols, one crate at a time
# (both export the same fmi2* names, so they never link into one binary).
phase "C-ABI tests of the plant FMU"
cargo test --release -p fmu-plant --features fmu-export
phase "C-ABI tests of the controller FMU"
cargo test --release -p fmu-controller --features fmu-export
# The fmpy tests package the FMUs with the release `smartbeam` binary, which
# `cargo test --release --workspace` has already built into target/release
# (its integration tests run it). A separate `cargo build -p smartbeam-tools`
# resolves different dependency features and rebuilt half the graph (~2.5 min).
test -x target/release/smartbeam || { echo "target/release/smartbeam missing" >&2; exit 1; }
phase "pytest (fmpy-driven FMU, co-simulation and demo tests)"
python -m pytest -q tests
phase "done"
