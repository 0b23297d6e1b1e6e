#!/usr/bin/env bash
# FMI fuzzing beyond the suite's bounded run (tests/test_fuzz.py): `scripts/fuzz.sh N
# [SEED] [FMI]` runs N random call sequences (default 20000, seeds SEED .. SEED+N-1,
# default 1) against both FMUs of the product build, exported as FMI 2.0 (FMI=2: all 34
# FMI 2.0 functions), FMI 3.0 (FMI=3: every FMI 3.0 function they export) or both
# (FMI=all, the default: N trials of each), each batch of trials in a child process
# (smartbeam-fuzz, fmi2/fuzz). It prints every failure with its seed and, last, a JSON
# summary per version (trials, calls, failures, seconds); the exit status is 1 if
# anything failed. Rerun one trial with
#   target/x86_64-unknown-linux-gnu/release/smartbeam-fuzz --fmu … --seed S --trials 1
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
trials="${1:-20000}"
seed="${2:-1}"
smartbeam_build >&2
versions="${3:-all}"
[ "$versions" = all ] && versions="2 3"
work="$(mktemp -d "${TMPDIR:-/tmp}/smartbeam-fuzz-fmus.XXXXXX")"
trap 'rm -rf "$work"' EXIT
status=0
for fmi in $versions; do
    mkdir -p "$work/$fmi"
    "$SMARTBEAM_BUILD_DIR/smartbeam" export plant --fmi "$fmi" --out "$work/$fmi" >&2
    "$SMARTBEAM_BUILD_DIR/smartbeam" export controller --fmi "$fmi" \
        --controller "$SMARTBEAM_ROOT/fmi2/fuzz/controller.json" --out "$work/$fmi" >&2
    # Every archive the two exports wrote (the file names are the FMUs' identities').
    fmu_args=()
    for f in "$work/$fmi"/*.fmu; do
        fmu_args+=(--fmu "$f")
    done
    echo "[fuzz] FMI $fmi.0" >&2
    "$SMARTBEAM_BUILD_DIR/smartbeam-fuzz" "${fmu_args[@]}" --trials "$trials" --seed "$seed" ||
        status=1
done
exit "$status"
