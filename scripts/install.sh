#!/usr/bin/env bash
# Installs smartbeam into PREFIX (default: ~/.local):
#
#   PREFIX/bin/smartbeam
#   PREFIX/lib/smartbeam/linux64/SmartBeamPlant.so
#   PREFIX/lib/smartbeam/linux64/SmartBeamController.so
#
# `smartbeam` finds the FMU libraries from its own path (../lib/smartbeam/linux64), so
# the installed tool exports FMUs with no source tree, cargo or libclang. The build is
# the one of scripts/build.sh (a no-op when nothing changed). Each file is copied to a
# temporary name and renamed into place, so a failed install leaves the old one intact.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
prefix="${1:-$HOME/.local}"
smartbeam_build >&2
smartbeam_install_file() { # SRC DEST MODE
    local tmp
    mkdir -p "$(dirname "$2")"
    tmp="$(dirname "$2")/.$(basename "$2").tmp-$$"
    install -m "$3" "$1" "$tmp"
    mv -f "$tmp" "$2"
}
lib="$prefix/lib/smartbeam/linux64"
smartbeam_install_file "$SMARTBEAM_BUILD_DIR/libfmu_plant_cdylib.so" "$lib/SmartBeamPlant.so" 0755
smartbeam_install_file "$SMARTBEAM_BUILD_DIR/libfmu_controller_cdylib.so" "$lib/SmartBeamController.so" 0755
smartbeam_install_file "$SMARTBEAM_BUILD_DIR/smartbeam" "$prefix/bin/smartbeam" 0755
echo "installed $prefix/bin/smartbeam (FMU libraries in $lib)" >&2
