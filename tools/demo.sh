#!/bin/sh
# The demo job: bake the sample venue, then run the runtime half on it.
# Usage: tools/demo.sh BUILD_DIR. Prints which stages ran; later issues add stages.
set -eu
B=$1
out=${LUX_DEMO_OUT:-build/demo}
mkdir -p "$out"
echo "luxpaint demo: $("$B/bin/luxpaint" --version), $("$B/bin/luxbake" --version)"
venue=scenes/blackbox/venue.ini
if [ ! -f "$venue" ]; then
  echo "demo: the sample venue ($venue) is not in this build yet: stages run: version checks only"
  exit 0
fi
"$B/bin/luxbake" "$venue" -o "$out/blackbox.lpv"
"$B/bin/luxpaint" demo "$out/blackbox.lpv"
