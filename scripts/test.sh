#!/usr/bin/env bash
# The whole test suite: Rust unit/integration tests (including the in-process
# C-ABI tests of both FMUs), then the fmpy-driven Python tests in tests/.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$SMARTBEAM_ROOT"
cargo test --workspace
# The FMU crates' C-ABI tests need the exported symbols, one crate at a time
# (both export the same fmi2* names, so they never link into one binary).
cargo test -p fmu-plant --features fmu-export
cargo test -p fmu-controller --features fmu-export
# The fmpy tests package the FMUs with the release `smartbeam` binary.
cargo build --release -p smartbeam-tools
python -m pytest -q tests
