#!/bin/sh
# Calculation-grid bake cost (bake/grids.c): luxbake's time_grids_ms per 1,000 grid points
# on the shipped venues, the grids' spacing varied (the points' direct light is exact per
# luminaire sample with an occlusion ray each; the bounced part is a gather of the venue's
# rays per point). Prints one Markdown section. Usage: bench/bench_grids.sh BUILD_DIR
set -eu
B=$1
out=bench/out/grids
mkdir -p "$out"
root=$(pwd)
echo "## Calculation grids: bake cost per 1,000 points"
echo
echo "\`bench/bench_grids.sh\`: each shipped venue baked by \`luxbake --threads 2\` with its"
echo "[grid] spacing set as listed (everything else as shipped); time_grids_ms is the grid"
echo "stage alone (direct with visibility + bounced gather), after the caches' S is done."
echo
echo "| venue | luminaires | grid spacing (m) | grid points | occlusion rays | gather rays | grid time (ms) | ms per 1,000 points | whole bake (ms) |"
echo "|---|---:|---:|---:|---:|---:|---:|---:|---:|"
for v in meeting blackbox; do
  for sp in 0.5 0.25 0.125; do
    ini=$out/$v-$sp.ini
    sed -e "s|^model = |model = $root/scenes/$v/|" -e "s|= \.\./ies/|= $root/scenes/ies/|" \
        -e "/^\[grid /,/^\[/ s|^spacing = .*|spacing = $sp|" "scenes/$v/venue.ini" >"$ini"
    "$B/bin/luxbake" "$ini" -o "$out/$v-$sp.lpv" --threads 2 >"$out/$v-$sp.out" 2>/dev/null
    k() { sed -n "s/^$1 //p" "$out/$v-$sp.out"; }
    np=$(k grid_points); ms=$(k time_grids_ms)
    per=$(awk -v m="$ms" -v n="$np" 'BEGIN { printf "%.0f", 1000 * m / n }')
    echo "| $v | $(k luminaires) | $sp | $np | $(k grid_occlusion_rays) | $(k grid_gather_rays) | $ms | $per | $(k time_ms) |"
  done
done
echo
