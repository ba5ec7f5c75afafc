#!/bin/sh
# luxbake speed and accuracy costs on ../shared/scenes/office-renderpark (50 luminaires
# placed by bench/office_venue.sh). Prints one Markdown section; skips when ../shared is
# absent. Usage: bench/bench_bake.sh BUILD_DIR
set -eu
B=$1
shared=${LUX_SHARED:-../shared}
if [ ! -f "$shared/scenes/office-renderpark/office2.obj" ]; then
  echo "## luxbake"; echo; echo "Skipped: $shared/scenes/office-renderpark is absent."; echo
  exit 0
fi
mkdir -p bench/out
bench/office_venue.sh "$shared" bench/out/office.ini
"$B/bench/bench_bake" bench/out/office.ini bench/out
