#!/usr/bin/env bash
# Renders an HTML report (`smartbeam demo`'s report.html) to a PNG with Debian's headless
# Chromium, to look at the page as a browser lays it out.
#
#   bash scripts/screenshot-report.sh REPORT.html OUT.png [WIDTH,HEIGHT]
#
# WIDTH,HEIGHT is the browser window in CSS pixels (default 1280,4000); the PNG is that
# size, the page cut off below HEIGHT. Chromium comes from the `chromium` package: as root
# this installs it (apt-get update first), otherwise it says what to install. Each run
# uses a new, empty browser profile and leaves nothing behind.
set -euo pipefail
if [ $# -lt 2 ] || [ $# -gt 3 ]; then
    echo "usage: $0 REPORT.html OUT.png [WIDTH,HEIGHT]" >&2
    exit 2
fi
report="$1"
png="$2"
size="${3:-1280,4000}"
if [ ! -f "$report" ]; then
    echo "$0: no such report: $report" >&2
    exit 1
fi
if ! [[ "$size" =~ ^[0-9]+,[0-9]+$ ]]; then
    echo "$0: window size must be WIDTH,HEIGHT in pixels, found $size" >&2
    exit 2
fi
# shellcheck source=scripts/system-packages.sh
source "$(dirname "${BASH_SOURCE[0]}")/system-packages.sh"
smartbeam_system_packages chromium chromium || exit 1

report_abs="$(cd "$(dirname "$report")" && pwd)/$(basename "$report")"
png_dir="$(dirname "$png")"
mkdir -p "$png_dir"
png_abs="$(cd "$png_dir" && pwd)/$(basename "$png")"
profile="$(mktemp -d "${TMPDIR:-/tmp}/smartbeam-chromium-XXXXXX")"
trap 'rm -rf "$profile"' EXIT
rm -f "$png_abs"
# Chromium's own messages (GPU, D-Bus, crash reporter) go to its log, shown on failure.
log="$profile/chromium.log"
if ! chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
    --disable-background-networking --disable-component-update --disable-sync \
    --hide-scrollbars --user-data-dir="$profile/user-data" --screenshot="$png_abs" \
    --window-size="$size" "file://${report_abs// /%20}" >"$log" 2>&1 || [ ! -s "$png_abs" ]; then
    echo "$0: chromium wrote no screenshot of $report; its output:" >&2
    cat "$log" >&2
    exit 1
fi
echo "$png_abs"
