#!/usr/bin/env bash
# FMI fuzzing beyond the suite's bounded run (tests/test_fuzz.py): `scripts/fuzz.sh N
# [SEED]` runs N random call sequences (default 20000, seeds SEED .. SEED+N-1, default 1)
# over all 34 FMI 2.0 functions against both FMUs of the product build, each batch of
# trials in a child process (smartbeam-fuzz, fmi2/fuzz). It prints every failure with
# its seed and, last, a JSON summary (trials, calls, failures, seconds); the exit status
# is 1 if anything failed. Rerun one trial with
#   target/x86_64-unknown-linux-gnu/release/smartbeam-fuzz --fmu … --seed S --trials 1
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
trials="${1:-20000}"
seed="${2:-1}"
smartbeam_build >&2
work="$(mktemp -d "${TMPDIR:-/tmp}/smartbeam-fuzz-fmus.XXXXXX")"
trap 'rm -rf "$work"' EXIT
"$SMARTBEAM_BUILD_DIR/smartbeam" export plant --out "$work" >&2
"$SMARTBEAM_BUILD_DIR/smartbeam" export controller \
    --controller "$SMARTBEAM_ROOT/fmi2/fuzz/controller.json" --out "$work" >&2
# Every archive the two exports wrote (the file names are the FMUs' identities').
fmu_args=()
for f in "$work"/*.fmu; do
    fmu_args+=(--fmu "$f")
done
"$SMARTBEAM_BUILD_DIR/smartbeam-fuzz" "${fmu_args[@]}" --trials "$trials" --seed "$seed"
