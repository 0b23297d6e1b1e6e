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

# The Python package (python/, PyO3 + maturin) is one more crate of the same graph. Its
# extension is compiled by maturin (smartbeam_python_package), the rest by cargo; both see
# the same pyo3 settings (exported here, equal to what maturin hands its cargo), so the
# pyo3 build script gives one answer and nothing is compiled twice. Without them, or with
# smartbeam-python left out of a cargo invocation, cargo would unify different features
# (pyo3's macros need more of syn) and build a second copy of every dependency.
PYO3_PYTHON="$VENV/bin/python"
PYO3_BUILD_EXTENSION_MODULE=1
PYO3_ENVIRONMENT_SIGNATURE="$("$PYO3_PYTHON" -c 'import platform, struct, sys; print("%s-%d.%d-%dbit" % (platform.python_implementation().lower(), sys.version_info[0], sys.version_info[1], 8 * struct.calcsize("P")))')"
# maturin writes the interpreter's description there before it compiles.
PYO3_CONFIG_FILE="$SMARTBEAM_ROOT/target/maturin/pyo3-config-$SMARTBEAM_TARGET-$("$PYO3_PYTHON" -c 'import sys; print(f"{sys.version_info[0]}.{sys.version_info[1]}")')-abi3.txt"
export PYO3_PYTHON PYO3_BUILD_EXTENSION_MODULE PYO3_ENVIRONMENT_SIGNATURE PYO3_CONFIG_FILE

# Runs `cargo zigbuild ARGS… --release --target <triple>.<glibc>`: smartbeam_build is the
# product build, `smartbeam_cargo test --workspace` the tests; both share one target
# directory and one set of compiled dependencies.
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
    # pyo3's build script reads the interpreter description maturin writes: have it.
    if [ ! -f "$PYO3_CONFIG_FILE" ]; then
        smartbeam_python_package
    fi
    (cd "$SMARTBEAM_ROOT/target" &&
        cargo-zigbuild "$sub" --manifest-path "$SMARTBEAM_ROOT/Cargo.toml" --release \
            --target "$SMARTBEAM_TARGET.$SMARTBEAM_GLIBC" "$@")
}

# The product build: the Python package first (maturin writes the pyo3 configuration the
# workspace build then reads), then the binary and both FMU libraries.
smartbeam_build() {
    smartbeam_python_package
    smartbeam_cargo build --workspace
}

# Builds the Python package `smartbeam` as a wheel in target/wheels and installs it into
# the venv unless that wheel is installed already. maturin's cargo is
# scripts/maturin-cargo, which hands `cargo rustc` to cargo-zigbuild exactly as
# smartbeam_cargo does (a plain `maturin build --zig` would rebuild every dependency).
smartbeam_python_package() {
    local wheels="$SMARTBEAM_ROOT/target/wheels" whl stamp
    # maturin reads PYO3_CONFIG_FILE as an input; it writes that same file itself and
    # hands its path to its cargo, so it must not see the variable before the file exists.
    (cd "$SMARTBEAM_ROOT/python" &&
        env -u PYO3_CONFIG_FILE CARGO="$SMARTBEAM_ROOT/scripts/maturin-cargo" maturin build --release \
            --target "$SMARTBEAM_TARGET" --compatibility manylinux2014 \
            --interpreter "$VENV/bin/python" --out "$wheels" >&2)
    whl="$(ls -t "$wheels"/smartbeam-*.whl | head -n 1)"
    stamp="$VENV/.smartbeam-wheel"
    if [ ! -f "$stamp" ] || ! cmp -s "$whl" "$stamp"; then
        "$VENV/bin/python" -m pip install --quiet --disable-pip-version-check \
            --force-reinstall --no-deps "$whl" >&2
        cp "$whl" "$stamp"
    fi
}
