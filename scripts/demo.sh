#!/usr/bin/env bash
# The main job (see README): the end-to-end demo on the default beam -- model,
# H-infinity synthesis, both FMUs, 60 s of Kaimal wind, co-simulation through
# the two FMUs without and with control, the figures and report.html in OUT
# (default: out/). Extra arguments go to `smartbeam demo` (e.g. --quiet,
# --config FILE, --wind measured.csv).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
smartbeam_build
out="${1:-out}"
shift || true
cd "$SMARTBEAM_ROOT"
"$SMARTBEAM_BUILD_DIR/smartbeam" demo --out "$out" "$@"
