#!/bin/sh
# Per-pixel direct light (issue 16): lit frames per second at 1280x720 with every lit
# luminaire's direct light evaluated per pixel with shadow maps, against the cache-only lit
# view, and the shadow maps' set-up time and memory, for each view of each shipped venue
# with its solved look (the look `solve` makes from the venue's targets.ini, as the demo
# does) and, for the black box, with all 40 luminaires at full (the issue's goal: >= 10 fps
# with 40 luminaires). Prints a Markdown section for bench/REPORT.md.
# Usage: bench/bench_direct.sh BUILD_DIR
set -u
B=$1
prog=$B/bench/bench_direct
export LP_NUM_THREADS=${LP_NUM_THREADS:-2}
export GALLIUM_DRIVER=${GALLIUM_DRIVER:-llvmpipe}
tmp=$(mktemp -d /tmp/lxbench.XXXXXX)
trap 'rm -rf "$tmp"' EXIT

echo "## Per-pixel direct light"
echo
if [ ! -x "$prog" ] || [ ! -x "$B/bin/luxbake" ]; then
  echo "bench_direct or luxbake is not built."
  exit 0
fi
echo "Command per venue: \`LP_NUM_THREADS=2 $prog --frames 5 [--look LOOK.ini] VENUE.lpv\`;"
echo "fps is wall clock per whole lit frame, in brackets 2 / (CPU seconds per frame), the fps"
echo "both cores would give if free. Maps: layers (one per spot or narrow IES frustum, six per"
echo "cube) x side; set-up renders and reads them back once. Kept: tile-luminaire pairs left"
echo "after culling by cone."
echo
echo "| venue | view | lit | maps | MiB | set-up ms | direct fps | cache-only fps | kept |"
echo "|---|---|---|---|---|---|---|---|---|"
for ini in scenes/*/venue.ini; do
  name=$(basename "$(dirname "$ini")")
  lpv=$tmp/$name.lpv
  if ! timeout 300 "$B/bin/luxbake" "$ini" -o "$lpv" >"$tmp/$name.bake" 2>&1; then
    echo "| $name | not measured: luxbake failed | | | | | | | |"
    continue
  fi
  look=
  t=$(dirname "$ini")/targets.ini
  if [ -f "$t" ] && "$B/bin/luxpaint" solve "$lpv" --targets "$t" --state none \
      -o "$tmp/$name.look.ini" >/dev/null 2>&1; then
    look="--look $tmp/$name.look.ini"
  fi
  # shellcheck disable=SC2086
  "$prog" --frames 5 $look "$lpv" 2>>"$tmp/err"
  [ "$name" = blackbox ] && "$prog" --frames 5 "$lpv" 2>>"$tmp/err"
  echo "$name|$lpv|$look" >>"$tmp/venues"
done
echo
echo "### Relit frames (render/relight.h: the relighting cache of a fixed view)"
echo
echo "Command per venue: \`LP_NUM_THREADS=2 $prog --frames 5 --relight 160 [--look LOOK.ini] VENUE.lpv\`."
echo "A fade of the look on a fixed view: frame k at the look's levels x (0.55 + 0.45 cos(k/4)),"
echo "the caches' bounced part (S - S_direct) x recomputed each frame, then rnd_render (the"
echo "renderer's lit-frame call, per-pixel direct light on) from the cache; 20 frames after the"
echo "first. fps: wall clock, in brackets 1 / (CPU seconds per frame; relit frames run on one"
echo "thread, no GL pass). Build: the first frame of the view (one cache-only frame, the blend"
echo "weights, three luminaires per direct pass, read back). Cache: fixed part (rho, the linear"
echo "frame, mask, scratch; 1280x720) + this view's part (weights, direct blocks), MiB."
echo "Frame CPU ms: process CPU time in rnd_render per relit frame (the sums, tone"
echo "mapping and markers; nothing else runs for it), the figure least disturbed by other load."
echo "Phases: wall ms of the sums + the tone mapping (log-average and map)."
echo
echo "| venue | view | lit | relit | build ms | cache MiB | blocks | frame CPU ms | phases ms | fade fps |"
echo "|---|---|---|---|---|---|---|---|---|---|"
while IFS='|' read -r name lpv look; do
  # shellcheck disable=SC2086
  "$prog" --frames 5 --relight 160 $look "$lpv" 2>>"$tmp/err"
  [ "$name" = blackbox ] && "$prog" --frames 5 --relight 160 "$lpv" 2>>"$tmp/err"
done <"$tmp/venues"
echo
echo "- load average while measuring: $(cut -d' ' -f1-3 /proc/loadavg) (other work on the machine slows llvmpipe)"
[ -s "$tmp/err" ] && echo "- messages: $(tail -n 3 "$tmp/err" | tr '\n' ' ')"
echo
