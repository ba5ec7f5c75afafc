#!/bin/sh
# luxpaint serve: stroke-to-new-frame latency seen by the browser (headless Chromium via
# Selenium: pointer up to the new image decoded), median and 95th percentile, for each
# shipped venue's first view at 1280x720. Prints a REPORT.md section.
# Usage: bench/bench_serve.sh BUILD_DIR [STROKES]
set -eu
B=$1
N=${2:-30}
tmp=$(mktemp -d)
export SERVE_TMP="$tmp" LUXPAINT="$B/bin/luxpaint" LUXBAKE="$B/bin/luxbake" LUX_ROOT=$(pwd)
venues=""
for s in blackbox gallery meeting; do
  "$B/bin/luxbake" "scenes/$s/venue.ini" -o "$tmp/$s.lpv" >"$tmp/$s.bake.log" 2>&1 && venues="$venues $tmp/$s.lpv"
done
echo "## luxpaint serve: stroke to new frame in the browser"
echo
echo "One click on #view = one stroke: POST /api/stroke (paint, solve), then GET /api/frame (render,"
echo "PNG) and the image decoded, timed in the page from pointer down to the new image's load event."
echo "$N strokes per venue at random points of its first view (1280x720), headless Chromium."
echo "Command: \`bench/bench_serve.sh build/host $N\`. Goal: median <= 150 ms."
echo
echo "| venue | strokes | median ms | p95 ms |"
echo "|---|---|---|---|"
# shellcheck disable=SC2086
/usr/bin/python3 tests/browser_serve.py --bench "$N" $venues |
  sed -n 's/^serve_latency \([a-z]*\)\.lpv strokes \([0-9]*\) median_ms \([0-9.]*\) p95_ms \([0-9.]*\)$/| \1 | \2 | \3 | \4 |/p'
echo
rm -rf "$tmp"
