#!/usr/bin/env bash
# Loads a self-contained cullbench page (the history dashboard, a REPORT.html) in headless
# chromium, with the network cut off, and checks the page's own verdict (report/html.rs writes
# `data-selfcheck` on <body>: every chart drew, every image decoded, nothing was fetched, no
# script error) and chromium's console log. Keeps a screenshot.
#   scripts/browser-check.sh PAGE.html SCREENSHOT.png
# Exit 0 when the page passes, 1 when it fails (the reason on stderr), 2 on bad use.
set -u
page="${1:?usage: browser-check.sh PAGE.html SCREENSHOT.png}"
shot="${2:?usage: browser-check.sh PAGE.html SCREENSHOT.png}"
browser="$(command -v chromium || command -v chromium-browser || command -v google-chrome || true)"
[ -n "$browser" ] || { echo "browser-check: no chromium (Debian: apt-get install -y chromium)" >&2; exit 2; }
[ -f "$page" ] || { echo "browser-check: $page: no such file" >&2; exit 2; }
url="file://$(realpath "$page")"
profile="$(mktemp -d)"
trap 'rm -rf "$profile"' EXIT
# --proxy-server to a closed port: any network fetch fails (and is then counted by the page).
common=(--headless --no-sandbox --disable-gpu --user-data-dir="$profile" --proxy-server=127.0.0.1:9
        --no-first-run --hide-scrollbars --virtual-time-budget=10000 --enable-logging=stderr --v=0)
dom="$("$browser" "${common[@]}" --dump-dom "$url" 2>"$profile/console.log")"
verdict="$(printf '%s' "$dom" | grep -o 'data-selfcheck="[^"]*"' | head -1)"
"$browser" "${common[@]}" --window-size=1280,2400 --screenshot="$(realpath -m "$shot")" "$url" 2>/dev/null
errors="$(grep -E 'CONSOLE.*(Uncaught|Error|error)' "$profile/console.log" || true)"
status=0
if [ -z "$verdict" ]; then
    echo "browser-check: $page: the page's self-check never ran (no data-selfcheck)" >&2; status=1
elif [[ "$verdict" != 'data-selfcheck="ok'* ]]; then
    echo "browser-check: $page: $verdict" >&2; status=1
fi
if [ -n "$errors" ]; then
    echo "browser-check: $page: console errors:" >&2; echo "$errors" >&2; status=1
fi
[ -s "$shot" ] || { echo "browser-check: no screenshot written to $shot" >&2; status=1; }
[ $status = 0 ] && echo "browser-check: $page: ${verdict#data-selfcheck=}; screenshot $shot"
exit $status
