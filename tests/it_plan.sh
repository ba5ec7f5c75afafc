# luxpaint plan on a venue with candidate sets: a look naming three candidates gives three
# CSV rows, highest hanging position first, output = level x flux with the flux of the
# type in closed form (isotropic: 4 pi I, Lambertian: pi I0), power = level x watts, and
# the set of each row; unused candidates are left out.
. "$LUX_ROOT/tests/lib.sh"
d="$LUX_TMP/it_plan"
mkdir -p "$d"

. "$LUX_ROOT/tests/room.sh"
write_room "$d" 4 3 3 0.2 0.5
cat >"$d/venue.ini" <<'EOF'
[venue]
name = planroom
model = room.obj
[bake]
spacing = 0.5
rays = 16
bounces = 1
[luminaire HOUSE]
type = isotropic
position = 2, 2.9, 1.5
intensity = 100
[candidates grid]
surface = ceiling
spacing = 1
type = lambertian
intensity = 400
aim = down
watts = 25
[candidates boom]
points = 0.2,1.5,1; 0.2,2.5,1; 0.2,2.0,2
type = isotropic
intensity = 200
EOF
if ! "$LUXBAKE" "$d/venue.ini" -o "$d/venue.lpv" >"$d/bake.out" 2>&1; then
  bad "bake failed: $(cat "$d/bake.out")"
  it_done; exit
fi
ok
# two of the boom (heights 2.5 and 2.0) and one of the grid (2.98), plus an unused one
cat >"$d/look.ini" <<'EOF'
[look]
boom.001 = 0.5
boom.002 = 0.25
grid.003 = 0.8
grid.000 = 0
EOF
expect_exit 0 $LUXPAINT plan "$d/venue.lpv" --look "$d/look.ini" -o "$d/plan.csv"
expect_grep '^fixtures_used 3$' "$out"
expect_grep '^candidate_set grid 1 of [0-9]+$' "$out"
expect_grep '^candidate_set boom 2 of 3$' "$out"
expect_grep '^\| grid.003 \| lambertian ' "$out"
rows=$(tail -n +2 "$d/plan.csv")
[ "$(printf '%s\n' "$rows" | wc -l)" -eq 3 ] && ok || bad "plan rows: $rows"
names=$(printf '%s\n' "$rows" | cut -d, -f1 | tr '\n' ' ')
[ "$names" = "grid.003 boom.001 boom.002 " ] && ok || bad "order by height: $names"
# output lm = level x flux of the type; power only where the set gives watts
printf '%s\n' "$rows" | awk -F, '
  function near(a, b) { return (a - b < 0.1 && b - a < 0.1) }
  $1 == "grid.003" { pi = 3.14159265358979; if (!near($10, 0.8 * pi * 400) || !near($11, 20) || $12 != "grid") bad = 1; n++ }
  $1 == "boom.001" { pi = 3.14159265358979; if (!near($10, 0.5 * 4 * pi * 200) || $11 != "" || $12 != "boom") bad = 1; n++ }
  $1 == "boom.002" { pi = 3.14159265358979; if (!near($10, 0.25 * 4 * pi * 200) || $5 != "2.000") bad = 1; n++ }
  END { exit (bad || n != 3) }' && ok || bad "plan values: $rows"
# heights in the CSV are those the sets asked for
printf '%s\n' "$rows" | awk -F, '$1 == "boom.001" && $4 == "2.500" { f = 1 } END { exit !f }' \
  && ok || bad "boom.001 height: $rows"
# the plan view: a PNG with one marker per used fixture, inside the image
rm -f "$d/plan.png"
out=$($LUXPAINT plan "$d/venue.lpv" --look "$d/look.ini" -o "$d/plan2.csv" --png "$d/plan.png" 2>&1); rc=$?
[ $rc -eq 0 ] && ok || bad "plan --png exited $rc: $out"
[ "$(head -c 4 "$d/plan.png" | od -An -c | tr -d ' ')" = "211PNG" ] && ok || bad "no PNG written"
w=$(printf '%s\n' "$out" | awk '$1 == "png_width" { print $2 }')
h=$(printf '%s\n' "$out" | awk '$1 == "png_height" { print $2 }')
markers=$(printf '%s\n' "$out" | awk -v w="$w" -v h="$h" '$1 == "marker" && $4 >= 0 && $4 < w && $5 >= 0 && $5 < h { n++ } END { print n + 0 }')
[ "$markers" -eq 3 ] && ok || bad "markers inside the image: $markers of 3: $out"
expect_grep '^marker 1 grid.003 ' "$out"
# boom.001 and boom.002 hang at x = 0.2, grid.003 at x = 0.86: the two boom markers share
# an image column or row (the plan is straight down), the grid one does not
printf '%s\n' "$out" | awk '$1 == "marker" { x[$3] = $4; y[$3] = $5 }
  END { bx = x["boom.001"] - x["boom.002"]; by = y["boom.001"] - y["boom.002"];
        if (bx < 0) bx = -bx; if (by < 0) by = -by; exit !(bx < 1.5 || by < 1.5) }' \
  && ok || bad "boom markers not aligned: $out"
# a look naming a candidate the venue does not have is bad input, and nothing is written
printf '[look]\ngrid.999 = 1\n' >"$d/bad.ini"
rm -f "$d/bad.csv"
expect_exit 2 $LUXPAINT plan "$d/venue.lpv" --look "$d/bad.ini" -o "$d/bad.csv"
[ ! -e "$d/bad.csv" ] && ok || bad "partial plan written"
it_done
