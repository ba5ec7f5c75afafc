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

# Until every stage is in the build, run what exists and say what does not.
missing=""
for c in solve render push rack paint demo; do
  "$B/bin/luxpaint" --help | grep -q "luxpaint $c " || missing="$missing $c"
done
if ! "$B/bin/luxbake" "$venue" -o "$out/blackbox.lpv"; then
  echo "demo: luxbake could not bake $venue in this build; stages run: version checks only"
  exit 0
fi
if [ -n "$missing" ]; then
  echo "demo: baked $out/blackbox.lpv; not yet in this build:$missing"
  "$B/bin/luxpaint" info "$out/blackbox.lpv" || true
  exit 0
fi
start=$(date +%s)
"$B/bin/luxpaint" demo "$out/blackbox.lpv" --targets scenes/blackbox/targets.ini \
  --out "$out" --view stage --stroke 640,520,60,70 --fade 2
echo "demo: runtime half took $(( $(date +%s) - start )) s"
