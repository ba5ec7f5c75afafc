#!/bin/sh
# luxpaint serve: stroke-to-new-frame latency seen by the browser (headless Chromium via
# Selenium: pointer up to the new image decoded), median and 95th percentile, for each
# shipped venue's first view at 1280x720, and where the time goes (median per phase: the
# stroke request, the frame request, body + decode in the page; the server's render wall
# and CPU time, the renderer's passes, JPEG encoding, from its Server-Timing header).
# Prints a REPORT.md section, with the machine's load beside the figures.
# Usage: bench/bench_serve.sh BUILD_DIR [STROKES] [SERVE ARGS...]   (none: serve's defaults;
# e.g. --direct cache --memory 64M for frames from the caches)
set -eu
B=$1
N=${2:-30}
shift $(( $# >= 2 ? 2 : 1 ))
tmp=$(mktemp -d)
export SERVE_TMP="$tmp" LUXPAINT="$B/bin/luxpaint" LUXBAKE="$B/bin/luxbake" LUX_ROOT=$(pwd)
export SERVE_BENCH_ARGS="$*"
venues=""
for s in blackbox gallery meeting; do
  "$B/bin/luxbake" "scenes/$s/venue.ini" -o "$tmp/$s.lpv" >"$tmp/$s.bake.log" 2>&1 && venues="$venues $tmp/$s.lpv"
done
load0=$(cut -d' ' -f1-3 /proc/loadavg)
# shellcheck disable=SC2086
/usr/bin/python3 tests/browser_serve.py --bench "$N" $venues >"$tmp/out.txt"
load1=$(cut -d' ' -f1-3 /proc/loadavg)
echo "## luxpaint serve: stroke to new frame in the browser"
echo
echo "One click on #view = one stroke: POST /api/stroke (paint, solve), the WebSocket message and"
echo "GET /api/frame (JPEG, rendered ahead right after the solve), the image decoded; timed in"
echo "the page from pointer down to the new image's load event. $N strokes per venue at random"
echo "points of its first view (1280x720), headless Chromium, serve ${*:-with its defaults (the venue's memory =)}."
echo "Command: \`bench/bench_serve.sh build/host $N${*:+ $*}\`. Goal: median <= 150 ms."
echo "Load average (1, 5, 15 min) before: $load0, after: $load1 (2 cores, shared)."
echo
echo "How serve started (its own lines):"
echo
for s in blackbox gallery meeting; do
  if [ -f "$tmp/bench-$s.lpv.log" ]; then
    sed -n -e "s/^memory /- $s: memory /p" -e "s/^direct /- $s: direct /p" "$tmp/bench-$s.lpv.log"
  fi
done
echo
echo "| venue | strokes | median ms | p95 ms |"
echo "|---|---|---|---|"
sed -n 's/^serve_latency \([a-z]*\)\.lpv strokes \([0-9]*\) median_ms \([0-9.]*\) p95_ms \([0-9.]*\)$/| \1 | \2 | \3 | \4 |/p' "$tmp/out.txt"
echo
echo "Medians per phase, ms (stroke: pointer down to the stroke's answer; frame_req: the frame"
echo "request to its headers; decode: its body and decoding; render, render_cpu: the server's"
echo "wall clock and process CPU time of the frame; gbuffer, shade, post: the renderer's passes;"
echo "encode, encode_cpu: JPEG; paint, paint_cpu, solve, solve_cpu: the stroke in the server):"
echo
sed -n 's/^serve_phases \([a-z]*\)\.lpv \(.*\)$/- \1: \2/p' "$tmp/out.txt"
echo
rm -rf "$tmp"
