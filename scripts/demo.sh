#!/usr/bin/env bash
# The main job: the end-to-end demo on the default beam (see README).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
cd "$SMARTBEAM_ROOT"
cargo build --release -p smartbeam-tools
./target/release/smartbeam model --out "${1:-out}"
