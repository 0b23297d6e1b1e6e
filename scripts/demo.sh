#!/usr/bin/env bash
# The main job (see README): for now `smartbeam model` on the default beam;
# `smartbeam demo` replaces it once the default H-infinity synthesis finishes.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$SMARTBEAM_ROOT"
cargo build --release -p smartbeam-tools
./target/release/smartbeam model --out "${1:-out}"
