# shellcheck shell=bash
# The one build of the product, sourced by demo.sh, install.sh and test.sh after env.sh:
# a single cargo invocation builds the `smartbeam` binary and the FMU shared libraries
# (fmu-plant/cdylib, fmu-controller/cdylib for FMI 2.0; */cdylib3 for FMI 3.0) for Linux
# in one dependency graph, and a second one builds the same four libraries for Windows
# (smartbeam_win64_build).
#
# The Linux build links with zig (cargo-zigbuild, from the venv) against glibc 2.17, so
# the FMU binaries load on old Linux distributions and HIL targets (RHEL 7/8, Ubuntu
# 18.04+), not only on the machine that built them. Its artefacts land in
# $SMARTBEAM_BUILD_DIR, the Windows DLLs in $SMARTBEAM_WIN64_DIR.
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
# workspace build then reads), then the binary and both FMU libraries; beside them, in
# a second process, the FMU libraries for Windows (their own toolchain and target
# directory: the two builds share no lock, and the Windows one fills the cores the
# Linux build leaves idle). Its output goes to target/cross/build.log, shown when it
# fails or says something. Arguments are handed to the Linux workspace build (test.sh
# adds the test targets).
smartbeam_build() {
    SMARTBEAM_BUILD_WHEEL=1 smartbeam_build_tool "$@"
}

# smartbeam_build without the Python package (scripts/install.sh installs the tool and
# the FMU libraries only): the wheel is built only where it is missing (a fresh clone,
# whose workspace build needs the pyo3 configuration maturin writes), or with
# SMARTBEAM_BUILD_WHEEL=1.
smartbeam_build_tool() {
    local log="$SMARTBEAM_CROSS_DIR/build.log" pid status=0
    mkdir -p "$SMARTBEAM_CROSS_DIR"
    smartbeam_win64_build >"$log" 2>&1 &
    pid=$!
    if [ "${SMARTBEAM_BUILD_WHEEL:-0}" = 1 ] || [ ! -f "$PYO3_CONFIG_FILE" ]; then
        smartbeam_python_package || status=$?
    fi
    [ "$status" != 0 ] || smartbeam_cargo build --workspace "$@" || status=$?
    if [ "$status" != 0 ]; then
        kill "$pid" 2>/dev/null || true
        wait "$pid" 2>/dev/null || true
        return "$status"
    fi
    wait "$pid" || {
        echo "[build] the win64 build failed; its log ($log):" >&2
        cat "$log" >&2
        return 1
    }
    grep -E '^\[(build|setup)\]|^(warning|error)' "$log" >&2 || true
    return "$status"
}

# The Windows build of the FMU libraries: x86_64-pc-windows-gnu, linked by mingw-w64's
# gcc with its C runtime and libgcc linked in (the DLLs import only Windows system DLLs),
# stripped, and exporting only the FMI API (scripts/win64-linker). Only the four cdylib
# crates (each FMU's FMI 2.0 and FMI 3.0 library) and what they link are compiled, into
# the cargo target directory target/cross/ (which `smartbeam export` looks in, beside
# target/<triple>/release/).
#
# The Windows standard library comes from one of two toolchains:
# - rustup's, where `rustup target add x86_64-pc-windows-gnu` was possible (a developer's
#   machine): the prebuilt standard library of the project's own Rust;
# - Debian's rustc-web/cargo-web (Rust 1.96) with rust-web-src (the standard library's
#   source), which `-Zbuild-std` compiles for the target. The scripts use it where rustup
#   cannot download targets (this project's CI machines); as root they install it (and
#   the mingw-w64 linker) with apt-get, otherwise they say what to install. That standard
#   library is built with unwinding (the FMU functions catch panics) and without
#   backtrace symbolization (addr2line, gimli, object): a DLL stripped of its symbols
#   has nothing for it to read.
# The test suite checks the DLLs it packs under wine, whichever toolchain built them.
SMARTBEAM_WIN64_TARGET="x86_64-pc-windows-gnu"
SMARTBEAM_CROSS_DIR="$SMARTBEAM_ROOT/target/cross"
SMARTBEAM_WIN64_DIR="$SMARTBEAM_CROSS_DIR/$SMARTBEAM_WIN64_TARGET/release"
SMARTBEAM_WIN64_PACKAGES="gcc-mingw-w64-x86-64 rustc-web cargo-web rust-web-src"
export SMARTBEAM_WIN64_TARGET SMARTBEAM_WIN64_DIR

# Prints the Windows toolchain to use (`rustup` or `debian`), nothing if there is none.
smartbeam_win64_toolchain() {
    command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || return 0
    if rustup target list --installed 2>/dev/null | grep -qx "$SMARTBEAM_WIN64_TARGET"; then
        echo rustup
    elif [ -x /usr/bin/rustc ] && [ -x /usr/bin/cargo ] &&
        [ -f /usr/lib/rustlib/src/rust/library/Cargo.lock ]; then
        echo debian
    fi
}

# Builds the win64 DLLs of both FMUs, FMI 2.0 and 3.0 (see above); without a toolchain
# it says what to install and leaves them out (`smartbeam export` then needs
# `--platform linux64`).
smartbeam_win64_build() {
    local toolchain
    toolchain="$(smartbeam_win64_toolchain)"
    if [ -z "$toolchain" ] && [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "[setup] installing the Windows cross toolchain: $SMARTBEAM_WIN64_PACKAGES" >&2
        # shellcheck disable=SC2086
        smartbeam_apt_install $SMARTBEAM_WIN64_PACKAGES ||
            echo "[setup] apt-get could not install $SMARTBEAM_WIN64_PACKAGES" >&2
        toolchain="$(smartbeam_win64_toolchain)"
    fi
    if [ -z "$toolchain" ]; then
        cat >&2 <<EOF
[build] the win64 FMU libraries were NOT built: no Windows cross toolchain here.
[build]   install it as root:  apt-get install $SMARTBEAM_WIN64_PACKAGES
[build]   or, with rustup:     rustup target add $SMARTBEAM_WIN64_TARGET  (and a mingw-w64 gcc)
[build] until then, export Linux-only FMUs: smartbeam export ... --platform linux64
EOF
        return 0
    fi
    local -a cargo=(cargo build)
    if [ "$toolchain" = debian ]; then
        cargo=(env RUSTC=/usr/bin/rustc RUSTC_BOOTSTRAP=1 /usr/bin/cargo build
            -Zbuild-std=std,panic_abort -Zbuild-std-features=panic-unwind)
    fi
    echo "[build] win64 FMU libraries ($toolchain toolchain)" >&2
    mkdir -p "$SMARTBEAM_CROSS_DIR"
    (cd "$SMARTBEAM_ROOT/target" &&
        CARGO_TARGET_DIR="$SMARTBEAM_CROSS_DIR" \
            CARGO_PROFILE_RELEASE_STRIP=symbols \
            CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER="$SMARTBEAM_ROOT/scripts/win64-linker" \
            "${cargo[@]}" --manifest-path "$SMARTBEAM_ROOT/Cargo.toml" --release \
            --target "$SMARTBEAM_WIN64_TARGET" -p fmu-plant-cdylib -p fmu-controller-cdylib \
            -p fmu-plant-cdylib3 -p fmu-controller-cdylib3)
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
        smartbeam_install_wheel "$VENV" "$whl"
        cp "$whl" "$stamp"
    fi
}

# Installs the wheel WHL into the venv VENV_DIR as `pip install WHL` would for a user:
# this wheel's files even at an unchanged version (--force-reinstall, which alone would
# reinstall the dependencies too), then its runtime dependencies (python/pyproject.toml's
# `dependencies`, from PyPI; those already installed are left as they are).
smartbeam_install_wheel() {
    local venv="$1" whl="$2"
    smartbeam_locked "$venv/.pip-lock" "$venv/bin/python" -m pip install --quiet \
        --disable-pip-version-check --force-reinstall --no-deps "$whl" >&2
    smartbeam_locked "$venv/.pip-lock" "$venv/bin/python" -m pip install --quiet \
        --disable-pip-version-check "$whl" >&2
}
