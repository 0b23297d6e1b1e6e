#!/usr/bin/env bash
# Installs smartbeam into PREFIX (default: ~/.local):
#
#   PREFIX/bin/smartbeam
#   PREFIX/lib/smartbeam/linux64/SmartBeamPlant.so
#   PREFIX/lib/smartbeam/linux64/SmartBeamController.so
#   PREFIX/lib/smartbeam/win64/SmartBeamPlant.dll
#   PREFIX/lib/smartbeam/win64/SmartBeamController.dll
#
# `smartbeam` finds the FMU libraries from its own path (../lib/smartbeam/<platform>), so
# the installed tool exports FMUs with no source tree, cargo or libclang. The win64 DLLs
# are installed when the build made them (see scripts/build.sh); without them the
# installed tool exports with `--platform linux64`. The build is
# the one of scripts/build.sh (a no-op when nothing changed). Each file is copied to a
# temporary name and renamed into place, so a failed install leaves the old one intact.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/env.sh"
prefix="${1:-$HOME/.local}"
smartbeam_build_tool >&2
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
win="$prefix/lib/smartbeam/win64"
if [ -f "$SMARTBEAM_WIN64_DIR/fmu_plant_cdylib.dll" ] && [ -f "$SMARTBEAM_WIN64_DIR/fmu_controller_cdylib.dll" ]; then
    smartbeam_install_file "$SMARTBEAM_WIN64_DIR/fmu_plant_cdylib.dll" "$win/SmartBeamPlant.dll" 0755
    smartbeam_install_file "$SMARTBEAM_WIN64_DIR/fmu_controller_cdylib.dll" "$win/SmartBeamController.dll" 0755
    lib="$lib and $win"
else
    echo "[install] no win64 FMU libraries to install (see the build's message above)" >&2
fi
smartbeam_install_file "$SMARTBEAM_BUILD_DIR/smartbeam" "$prefix/bin/smartbeam" 0755
echo "installed $prefix/bin/smartbeam (FMU libraries in $lib)" >&2
