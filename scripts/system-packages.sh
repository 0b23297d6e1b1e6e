# shellcheck shell=bash
# The one place that installs Debian packages for a missing command, sourced by env.sh and
# by the scripts that need no build (screenshot-report.sh).

# Runs CMD... holding the lock file LOCK (flock, from util-linux): scripts/test.sh installs
# the test tools while the build installs its own, and pip (one venv) or apt-get (one
# system) must not run twice at once. Without flock it runs unlocked.
smartbeam_locked() { # LOCK CMD...
    local lock="$1"
    shift
    if command -v flock >/dev/null 2>&1; then
        (flock 9 && "$@") 9>"$lock"
    else
        "$@"
    fi
}

# `apt-get update` and `apt-get install PACKAGE...` (as root), one apt-get at a time.
smartbeam_apt_install() {
    smartbeam_locked "${TMPDIR:-/tmp}/smartbeam-apt-lock" sh -c \
        'apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$@"' \
        apt-get "$@" >&2
}

# Installs the Debian packages PACKAGE... with apt-get when the command CMD is missing
# (as root; `apt-get update` first). Without root it says what to install and returns 1.
smartbeam_system_packages() { # CMD PACKAGE...
    local cmd="$1"
    shift
    command -v "$cmd" >/dev/null 2>&1 && return 0
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
        echo "[setup] installing $* (for $cmd)" >&2
        smartbeam_apt_install "$@" && command -v "$cmd" >/dev/null 2>&1 && return 0
    fi
    echo "[setup] $cmd is missing: install, as root, apt-get install $*" >&2
    return 1
}
