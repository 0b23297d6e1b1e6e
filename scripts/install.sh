#!/usr/bin/env bash
# Installs smartbeam into PREFIX (default: ~/.local):
#
#   PREFIX/bin/smartbeam
#   PREFIX/lib/smartbeam/linux64/SmartBeamPlant.so              FMI 2.0 libraries
#   PREFIX/lib/smartbeam/linux64/SmartBeamController.so
#   PREFIX/lib/smartbeam/win64/SmartBeamPlant.dll
#   PREFIX/lib/smartbeam/win64/SmartBeamController.dll
#   PREFIX/lib/smartbeam/x86_64-linux/SmartBeamPlant.so         FMI 3.0 libraries
#   PREFIX/lib/smartbeam/x86_64-linux/SmartBeamController.so
#   PREFIX/lib/smartbeam/x86_64-windows/SmartBeamPlant.dll
#   PREFIX/lib/smartbeam/x86_64-windows/SmartBeamController.dll
#
# `smartbeam` finds the FMU libraries from its own path (../lib/smartbeam/<platform>, the
# platform directory of the FMI version's archives), so the installed tool exports FMUs
# with no source tree, cargo or libclang. The Windows DLLs are installed when the build
# made them (see scripts/build.sh); without them the installed tool exports with
# `--platform linux64`. The build is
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
# One FMI version's libraries: the Linux ones into PREFIX/lib/smartbeam/LINUX_DIR, the
# Windows ones (when built) into WINDOWS_DIR; the cargo file names end in SUFFIX.
installed=""
smartbeam_install_fmu_libraries() { # LINUX_DIR WINDOWS_DIR SUFFIX
    local lib="$prefix/lib/smartbeam/$1" win="$prefix/lib/smartbeam/$2" s="$3"
    smartbeam_install_file "$SMARTBEAM_BUILD_DIR/libfmu_plant_cdylib$s.so" "$lib/SmartBeamPlant.so" 0755
    smartbeam_install_file "$SMARTBEAM_BUILD_DIR/libfmu_controller_cdylib$s.so" "$lib/SmartBeamController.so" 0755
    installed="$installed $lib"
    if [ -f "$SMARTBEAM_WIN64_DIR/fmu_plant_cdylib$s.dll" ] && [ -f "$SMARTBEAM_WIN64_DIR/fmu_controller_cdylib$s.dll" ]; then
        smartbeam_install_file "$SMARTBEAM_WIN64_DIR/fmu_plant_cdylib$s.dll" "$win/SmartBeamPlant.dll" 0755
        smartbeam_install_file "$SMARTBEAM_WIN64_DIR/fmu_controller_cdylib$s.dll" "$win/SmartBeamController.dll" 0755
        installed="$installed $win"
    else
        echo "[install] no Windows FMU libraries for $win (see the build's message above)" >&2
    fi
}
smartbeam_install_fmu_libraries linux64 win64 ""
smartbeam_install_fmu_libraries x86_64-linux x86_64-windows 3
smartbeam_install_file "$SMARTBEAM_BUILD_DIR/smartbeam" "$prefix/bin/smartbeam" 0755
echo "installed $prefix/bin/smartbeam (FMU libraries in${installed})" >&2
