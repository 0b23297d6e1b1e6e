# shellcheck shell=bash
# The one place that installs Debian packages for a missing command, sourced by env.sh and
# by the scripts that need no build (screenshot-report.sh).

# Installs the Debian packages PACKAGE... with apt-get when the command CMD is missing
# (as root; `apt-get update` first). Without root it says what to install and returns 1.
smartbeam_system_packages() { # CMD PACKAGE...
    local cmd="$1"
    shift
    command -v "$cmd" >/dev/null 2>&1 && return 0
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "[setup] installing $* (for $cmd)" >&2
        apt-get update -qq >&2 &&
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@" >&2 &&
            command -v "$cmd" >/dev/null 2>&1 && return 0
    fi
    echo "[setup] $cmd is missing: install, as root, apt-get install $*" >&2
    return 1
}
