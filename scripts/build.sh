# shellcheck shell=bash
# The one build of the product, sourced by demo.sh, install.sh and test.sh after env.sh:
# a single cargo invocation builds the `smartbeam` binary and both FMU shared libraries
# (fmu-plant/cdylib, fmu-controller/cdylib) in one dependency graph.
#
# It links with zig (cargo-zigbuild, from the venv) against glibc 2.17, so the FMU
# binaries load on old Linux distributions and HIL targets (RHEL 7/8, Ubuntu 18.04+),
# not only on the machine that built them. The artefacts land in $SMARTBEAM_BUILD_DIR.
SMARTBEAM_TARGET="x86_64-unknown-linux-gnu"
SMARTBEAM_GLIBC="2.17"
SMARTBEAM_BUILD_DIR="$SMARTBEAM_ROOT/target/$SMARTBEAM_TARGET/release"
export SMARTBEAM_TARGET SMARTBEAM_GLIBC SMARTBEAM_BUILD_DIR

# Runs `cargo zigbuild ARGS… --release --target <triple>.<glibc>`: `smartbeam_cargo build
# --workspace` is the product build, `smartbeam_cargo test --workspace` the tests, and
# both share one target directory and one set of compiled dependencies.
smartbeam_cargo() {
    local sub="$1"
    shift
    if [ "$sub" = build ]; then
        sub=zigbuild
    fi
    # Run from target/, not from the workspace root: zig reports its lib directory
    # relative to the working directory when it lies below it (the venv's zig does), and
    # cargo-zigbuild hands that relative path to bindgen, which runs elsewhere.
    mkdir -p "$SMARTBEAM_ROOT/target"
    (cd "$SMARTBEAM_ROOT/target" &&
        cargo-zigbuild "$sub" --manifest-path "$SMARTBEAM_ROOT/Cargo.toml" --release \
            --target "$SMARTBEAM_TARGET.$SMARTBEAM_GLIBC" "$@")
}

smartbeam_build() {
    smartbeam_cargo build --workspace
}
