#!/bin/sh
# Render a report's index.html with Debian's headless chromium, to look at it as a person would
# (not run in CI). Usage: scripts/screenshot.sh DIR [OUT.png] [WIDTHxHEIGHT]
#   DIR        a report directory (e.g. out/report from `ambfdi reproduce --report out/report`)
#   OUT.png    the screenshot (default DIR/screenshot.png)
#   WIDTHxHEIGHT  window size in pixels (default 1400x4000; the page is cut at the height)
# Installs chromium with apt-get when it is missing (needs root).
set -eu
dir=${1:?usage: scripts/screenshot.sh DIR [OUT.png] [WIDTHxHEIGHT]}
out=${2:-$dir/screenshot.png}
size=${3:-1400x4000}
page=$(cd "$dir" && pwd)/index.html
[ -f "$page" ] || { echo "no $page" >&2; exit 2; }
case "$out" in /*) ;; *) out=$(pwd)/$out ;; esac
if ! command -v chromium >/dev/null 2>&1; then
    apt-get install -y chromium
fi
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
chromium --headless --no-sandbox --disable-gpu --disable-quic --disable-background-networking \
    --disable-component-update --disable-sync --no-first-run --hide-scrollbars \
    --user-data-dir="$profile" --window-size="$(echo "$size" | tr x ,)" \
    --screenshot="$out" "file://$page" 2>/dev/null
echo "wrote $out"
