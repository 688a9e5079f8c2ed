#!/bin/sh
# Render a report's index.html with Debian's headless chromium as a person's browser would: a
# screenshot, and a layout check of every figure by the SVG's own text bounding boxes (no text
# outside the figure, across a plotting frame's edge or over another text; every axis label
# drawn). Prints one line per figure and exits 1 when any check fails, 2 on a usage error, 3 when
# chromium is missing (install it with `apt-get install -y chromium`).
# Usage: scripts/render_page.sh DIR [OUT.png] [WIDTHxHEIGHT]
#   DIR           a report directory (its index.html)
#   OUT.png       the screenshot (default DIR/screenshot.png)
#   WIDTHxHEIGHT  window size in pixels (default 1400x4000; the screenshot is cut at the height)
set -eu
dir=${1:?usage: scripts/render_page.sh DIR [OUT.png] [WIDTHxHEIGHT]}
out=${2:-$dir/screenshot.png}
size=${3:-1400x4000}
here=$(cd "$(dirname "$0")" && pwd)
page=$(cd "$dir" && pwd)/index.html
[ -f "$page" ] || { echo "no $page" >&2; exit 2; }
case "$out" in /*) ;; *) out=$(pwd)/$out ;; esac
command -v chromium >/dev/null 2>&1 || { echo "chromium is not installed" >&2; exit 3; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
flags="--headless --no-sandbox --disable-gpu --disable-quic --no-first-run --disable-background-networking --disable-component-update --disable-sync --hide-scrollbars"
# The screenshot of the page as it is.
chromium $flags --user-data-dir="$work/profile1" --window-size="$(echo "$size" | tr x ,)" \
    --screenshot="$out" "file://$page" >/dev/null 2>&1
echo "wrote $out"
# The layout check: a copy of the page with the check script run on load, its DOM dumped.
{
    sed 's#</body>##; s#</html>##' "$page"
    printf '<script>\n'
    cat "$here/layout_check.js"
    printf '</script>\n</body>\n</html>\n'
} > "$work/check.html"
chromium $flags --user-data-dir="$work/profile2" --window-size=1400,1000 \
    --dump-dom "file://$work/check.html" > "$work/dom.html" 2>/dev/null
report=$(sed -n '/<pre id="layout-report">/,/<\/pre>/p' "$work/dom.html" \
    | sed 's#.*<pre id="layout-report">##; s#</pre>.*##' \
    | sed 's/&quot;/"/g; s/&lt;/</g; s/&gt;/>/g; s/&amp;/\&/g')
[ -n "$report" ] || { echo "the layout check did not run" >&2; exit 1; }
printf '%s\n' "$report"
if printf '%s\n' "$report" | grep -q '^FAIL'; then exit 1; fi
