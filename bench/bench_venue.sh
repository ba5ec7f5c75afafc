#!/bin/sh
# What issue 15's decisions cost the bake on ../shared/scenes/office-renderpark (50
# luminaires, bench/office_venue.sh): sides from the geometry (the probe flood), covered
# and enclosed candidate points, the coverage pass, duplicate triangles and the connected
# parts, timed inside luxbake
# (time_venue_ms) against the whole bake (time_ms), median of 3 runs; and the same office
# with every face flipped (a copy written here), which must give the same caches.
# Prints one Markdown section; skips when ../shared is absent.
# Usage: bench/bench_venue.sh BUILD_DIR
set -eu
B=$1
shared=${LUX_SHARED:-../shared}
obj=$shared/scenes/office-renderpark/office2.obj
if [ ! -f "$obj" ]; then
  echo "## luxbake: cost of the venue decisions"; echo
  echo "Skipped: $shared/scenes/office-renderpark is absent."; echo
  exit 0
fi
out=bench/out/venue
mkdir -p "$out"
bench/office_venue.sh "$shared" "$out/office.ini"
cp "$shared/scenes/office-renderpark/office2.mtl" "$out/"
awk '/^f /{print "f", $2, $4, $3; next} {print}' "$obj" >"$out/flipped.obj"
sed "s|^model = .*|model = $(pwd)/$out/flipped.obj|" "$out/office.ini" >"$out/flipped.ini"
key() { sed -n "s/^$1 //p" "$2"; }
median3() { printf '%s\n%s\n%s\n' "$1" "$2" "$3" | sort -n | sed -n 2p; }
rows=""
for v in office flipped; do
  t=""; tv=""; tp=""; tr=""
  for i in 1 2 3; do
    "$B/bin/luxbake" "$out/$v.ini" -o "$out/$v.lpv" >"$out/$v.$i.txt" 2>/dev/null
    t="$t $(key time_ms "$out/$v.$i.txt")"
    tv="$tv $(key time_venue_ms "$out/$v.$i.txt")"
    tp="$tp $(key time_place_ms "$out/$v.$i.txt")"
    tr="$tr $(key time_reach_ms "$out/$v.$i.txt")"
  done
  set -- $t; mt=$(median3 "$@")
  set -- $tv; mv=$(median3 "$@")
  set -- $tp; mp=$(median3 "$@")
  set -- $tr; mr=$(median3 "$@")
  f=$out/$v.1.txt
  pct=$(awk "BEGIN{printf \"%.1f\", 100 * $mv / $mt}")
  pr=$(awk "BEGIN{printf \"%.1f\", 100 * $mr / $mt}")
  rows="$rows| $v | $(key caches "$f") | $(key faces_flipped "$f") | $(key faces_two_sided "$f") | $(key covered_dropped "$f") | $(key coplanar_overlaps "$f") | $mt | $mp | $mv | $pct % | $mr | $pr % |
"
done
echo "## luxbake: cost of the venue decisions (office-renderpark, 741 triangles)"
echo
echo "Sides decided from the geometry, covered and enclosed candidate points dropped, every"
echo "kept side reached, duplicate triangles dropped, connected parts found:"
echo "\`time_venue_ms\` (luxbake's own clock around"
echo "those stages) against \`time_ms\` (the whole bake), median of 3 runs each, 50"
echo "luminaires, spacing 0.178 m, 1000 rays. The flipped copy has every face's winding"
echo "reversed; its caches are the clean model's (same count, same side decisions)."
echo "\`time_reach_ms\`: the caches' reach along their surfaces (12 Embree rays a cache in"
echo "its tangent plane, out to its radius: how far it may blend before a wall stops it),"
echo "part of placement, not of the decisions column."
echo
echo "| model | caches | faces flipped | two-sided | covered dropped | coplanar | bake ms | placement ms | decisions ms | share | reach ms | share |"
echo "|---|---|---|---|---|---|---|---|---|---|---|---|"
printf '%s' "$rows"
echo
echo "Command: \`sh bench/bench_venue.sh build/host\` (part of \`make bench\`)."
echo
