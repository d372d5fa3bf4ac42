#!/usr/bin/env bash
# Loads an HTML report in headless Chromium (Debian's `chromium`) and checks that it loads without
# console errors, that every image decoded, that the page is no wider than the window (a wide
# table scrolls inside its box) and that no table cell holds raw JSON (the report's own script
# measures them on <body>), then takes a screenshot. Usage: check_report.sh REPORT.html SCREENSHOT.png MIN_IMAGES
set -u
report=$(readlink -f "$1"); shot=$2; min=$3
command -v chromium >/dev/null || { echo "FAIL chromium not installed (apt-get install chromium)"; exit 1; }
profile=$(mktemp -d)
trap 'rm -rf "$profile"' EXIT
flags=(--headless --no-sandbox --disable-gpu --disable-dev-shm-usage --user-data-dir="$profile")
dom=$(timeout 120 chromium "${flags[@]}" --enable-logging=stderr --v=0 --virtual-time-budget=5000 --dump-dom "file://$report" 2>"$shot.log")
shown=$(printf '%s' "$dom" | grep -o 'data-images-shown="[0-9]*/[0-9]*"' | head -1 | grep -o '[0-9]*/[0-9]*')
if [ -z "$shown" ]; then echo "FAIL $report: the page did not finish loading (no data-images-shown)"; exit 1; fi
ok=${shown%/*}; all=${shown#*/}
if [ "$ok" != "$all" ] || [ "$all" -lt "$min" ]; then echo "FAIL $report: images shown $shown (at least $min expected)"; exit 1; fi
if grep -E 'CONSOLE.*(Uncaught|Error)|Not allowed to load' "$shot.log"; then echo "FAIL $report: console errors"; exit 1; fi
overflow=$(printf '%s' "$dom" | grep -o 'data-page-overflow-px="[0-9]*"' | head -1 | grep -o '[0-9][0-9]*')
json=$(printf '%s' "$dom" | grep -o 'data-json-cells="[0-9]*"' | head -1 | grep -o '[0-9][0-9]*')
if [ "${overflow:-x}" != 0 ]; then echo "FAIL $report: the page is ${overflow:-?} px wider than the window (a table not in its scroll box)"; exit 1; fi
if [ "${json:-x}" != 0 ]; then echo "FAIL $report: ${json:-?} table cells hold raw JSON"; exit 1; fi
timeout 120 chromium "${flags[@]}" --window-size=1200,2400 --screenshot="$shot" "file://$report" >/dev/null 2>&1
[ -s "$shot" ] || { echo "FAIL $report: no screenshot"; exit 1; }
echo "ok   $report in headless Chromium: $shown images shown, no overflow, no JSON cells, screenshot $shot"
