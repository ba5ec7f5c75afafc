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
