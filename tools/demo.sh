#!/bin/sh
# The demo job: bake the black box sample venue, then run the runtime half on it
# (`luxpaint demo`: simulated rack, painted look, solve, previews, fade, read-back).
# Usage: tools/demo.sh BUILD_DIR
set -eu
B=$1
out=${LUX_DEMO_OUT:-build/demo}
mkdir -p "$out"
echo "demo: $("$B/bin/luxpaint" --version), $("$B/bin/luxbake" --version)"
venue=scenes/blackbox/venue.ini
"$B/bin/luxbake" "$venue" -o "$out/blackbox.lpv"
start=$(date +%s)
"$B/bin/luxpaint" demo "$out/blackbox.lpv" --targets scenes/blackbox/targets.ini \
  --out "$out" --view stage --stroke 640,520,60,70 --fade 2
echo "demo: runtime half took $(( $(date +%s) - start )) s"
echo "demo: to paint the venue in a browser, run on the box"
echo "  $B/bin/luxpaint serve $out/blackbox.lpv --listen 0.0.0.0:8080 --targets scenes/blackbox/targets.ini"
echo "and open the http://...:8080/?token=... address it prints (with the box's own address for 0.0.0.0)"
