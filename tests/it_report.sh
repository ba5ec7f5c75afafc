# luxpaint report: a grey room with two luminaires (one with watts =), a work plane, a
# vertical band and a view, baked by luxbake; the page opened in headless Chromium through
# Selenium (tests/report_check.py: no missing resource, every grid figure equal to
# measure --grid's, levels equal to the look's), the targets hook and the solve-output
# table, --targets (grid rows equal to measure --grid's figures, range verdicts and worst
# misses equal to solve's for the look solve wrote), and bad input leaving no page behind.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_report
rm -rf "$T"; mkdir -p "$T"
printf 'newmtl grey\nKd 0.5 0.5 0.5\n' >"$T/room.mtl"
# inward-facing box 6 x 3 x 4 m (the preview renders the side a triangle's winding faces)
{ echo "mtllib room.mtl"; echo "usemtl grey"
  for y in 0 3; do for p in "-3 -2" "3 -2" "3 2" "-3 2"; do
    set -- $p; echo "v $1 $y $2"; done; done
  printf 'f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 6 5\nf 1 2 6\nf 2 7 6\nf 2 3 7\n'
  printf 'f 3 8 7\nf 3 4 8\nf 4 5 8\nf 4 1 5\n'; } >"$T/room.obj"
cat >"$T/room.ini" <<'INI'
[venue]
name = Report room
model = room.obj
[material grey]
reflectance = 0.5
[luminaire DOWN1]
type = lambertian
position = -1.5, 2.9, 0
aim = -1.5, 0, 0
intensity = 800
watts = 36
register = 0
[luminaire SPOT<2>]
type = spot
position = 2, 2.8, 1.5
aim = 2, 1.2, -2
intensity = 5000
beam = 30
register = 1
[luminaire WASH3]
type = ies
position = 0, 2.9, -1.5
aim = 0, 0, -1.5
photometry = @ROOT@/scenes/ies/fresnel-50deg.ies
universe = 1
address = 10
address_fine = 11
[grid desk]
plane = -2.5,-1.5 2.5,1.5
height = 0.75
spacing = 0.5
[grid wall]
vertical = 2.9,-1.5 2.9,1.5
height = 1..2
facing = -3, 1.5, 0
spacing = 0.5
[view door]
eye = 2.8, 1.7, 1.9
target = -2, 0.8, -1.5
fov = 70
size = 480x270
INI
sed -i "s|@ROOT@|$LUX_ROOT|" "$T/room.ini"
if ! "$LUXBAKE" "$T/room.ini" -o "$T/room.lpv" --rays 64 --spacing 0.4 >"$T/bake.out" 2>&1; then
  bad "luxbake: $(tail -n 3 "$T/bake.out")"; it_done; exit $?
fi
printf '[look]\nDOWN1 = 0.8\nSPOT<2> = 0.35\n' >"$T/look.ini"
expect_exit 0 $LUXPAINT report "$T/room.lpv" --look "$T/look.ini" -o "$T/rep/"
expect_grep "^pngs 3$" "$out"
for f in index.html grid1-desk.png grid2-wall.png view1-door.png; do
  [ -s "$T/rep/$f" ] && ok || bad "the report has no $f"
done
expect_exit 0 $LUXPAINT measure "$T/room.lpv" --look "$T/look.ini"
printf '%s\n' "$out" >"$T/measure.txt"
# names are escaped, not pasted: SPOT<2> appears as text
grep -q 'SPOT&lt;2&gt;' "$T/rep/index.html" && ok || bad "SPOT<2> not escaped in the page"
grep -q '<td class="n">36</td>' "$T/rep/index.html" && ok || bad "watts = 36 not in the schedule"
# the schedule names the photometry file and the DMX patch as venue.ini gives them
grep -q '<td>fresnel-50deg.ies</td>' "$T/rep/index.html" && ok || bad "no photometry file in the schedule"
grep -q 'universe 1, address 10 (fine 11)' "$T/rep/index.html" && ok || bad "no DMX patch in the schedule"
grep -q 'unit 1, register 1 (scale 10000)' "$T/rep/index.html" && ok || bad "no Modbus patch in the schedule"
if /usr/bin/python3 "$LUX_ROOT/tests/report_check.py" "$T/rep" "$T/measure.txt" "$T/look.ini" \
    >"$T/check.out" 2>&1; then ok; else bad "report_check: $(cat "$T/check.out")"; fi
if grep -q "skipped" "$T/check.out" && ! grep -q "^[1-9][0-9]* passed" "$T/check.out"; then
  skip it_report "$(grep skipped: "$T/check.out")"
fi

# render --mode isolux on its own: the scale lines, the grid dots, lux at a probed pixel
expect_exit 0 $LUXPAINT render "$T/room.lpv" --look "$T/look.ini" --mode isolux --probe 240,200 \
  -o "$T/iso.png"
expect_grep "^isolux_step_lux [0-9.]+$" "$out"
expect_grep "^grid_dots [1-9][0-9]*$" "$out"
expect_grep "^probe_illuminance_lux [0-9.e+-]+$" "$out"
[ -s "$T/iso.png" ] && ok || bad "render --mode isolux wrote no PNG"

# the targets from a solve's output
printf 'objective 1.5\nconstraints 2\nconstraints_met no\nconstraints_missed 1\nconstraint_missed DESK point 3 min 300 got 250 miss_lux 50\n' >"$T/solve.txt"
expect_exit 0 $LUXPAINT report "$T/room.lpv" --look "$T/look.ini" -o "$T/rep2" --solve-out "$T/solve.txt"
grep -q 'data-key="constraint_missed">DESK point 3 min 300 got 250 miss_lux 50<' "$T/rep2/index.html" &&
  ok || bad "constraint_missed line not in the targets table"
grep -q 'class="n miss" data-key="constraints_met">no<' "$T/rep2/index.html" && ok ||
  bad "constraints_met not shown as missed"

# bad input: nothing half-written
expect_exit 1 $LUXPAINT report "$T/room.lpv" -o "$T/rep3"
printf '[look]\nNOBODY = 1\n' >"$T/bad.ini"
expect_exit 2 $LUXPAINT report "$T/room.lpv" --look "$T/bad.ini" -o "$T/rep4"
expect_grep "bad.ini" "$out"
[ ! -e "$T/rep4/index.html" ] && ok || bad "a refused report wrote index.html"
expect_exit 2 $LUXPAINT report "$T/room.lpv" --look "$T/look.ini" -o "$T/rep5" --solve-out "$T/none.txt"
[ ! -e "$T/rep5/index.html" ] && ok || bad "a refused report wrote index.html"
: >"$T/file"
expect_exit 3 $LUXPAINT report "$T/room.lpv" --look "$T/look.ini" -o "$T/file/sub"
# --targets: the look evaluated against every target, each figure equal to an independent
# computation: measure --grid's Em/Emin/U0 for the grid's rows, solve's constraint verdict
# and worst miss for the look solve wrote
cell() { # HTML TARGET KIND KEY -> the cell's text
  grep "data-target=\"$2\" data-kind=\"$3\"" "$1" | head -n 1 |
    sed "s/.*data-key=\"$4\"[^>]*>\([^<]*\)<.*/\1/"
}
mval() { printf '%s\n' "$1" | sed -n "s/^$2 //p" | head -n 1; }
close() { awk -v a="$1" -v b="$2" -v r="$3" 'BEGIN { d = a - b; if (d < 0) d = -d;
  s = b < 0 ? -b : b; exit !(a != "" && d <= r * s + 1e-9) }'; }
{ printf '[target walls]\nsurface = grey\nilluminance = 120\n'
  printf '[target desk]\ngrid = desk\nmin = 45\nuniformity = 0.15\n'
  printf '[target wall]\ngrid = wall\nilluminance = 90\n'; } >"$T/t1.ini"
# (min = 45 binds: the darkest desk point sits at 45 lx; U0 0.15 holds with room)
expect_exit 0 $LUXPAINT solve "$T/room.lpv" --targets "$T/t1.ini" -o "$T/l1.ini" --state none
s1=$out
expect_grep "^constraints_met yes$" "$s1"
expect_exit 0 $LUXPAINT report "$T/room.lpv" --look "$T/l1.ini" -o "$T/rep6" --targets "$T/t1.ini"
r6=$out
H="$T/rep6/index.html"
m1=$($LUXPAINT measure "$T/room.lpv" --look "$T/l1.ini" --grid desk)
m2=$($LUXPAINT measure "$T/room.lpv" --look "$T/l1.ini" --grid wall)
[ "$(cell "$H" desk min gives)" = "$(mval "$m1" emin_lux)" ] && ok ||
  bad "desk min gives $(cell "$H" desk min gives), measure --grid emin_lux $(mval "$m1" emin_lux)"
[ "$(cell "$H" desk uniformity gives)" = "$(mval "$m1" u0)" ] && ok ||
  bad "desk U0 gives $(cell "$H" desk uniformity gives), measure --grid u0 $(mval "$m1" u0)"
[ "$(cell "$H" wall illuminance gives)" = "$(mval "$m2" em_lux)" ] && ok ||
  bad "wall level gives $(cell "$H" wall illuminance gives), measure em_lux $(mval "$m2" em_lux)"
[ "$(cell "$H" desk min asks)" = 45 ] && [ "$(cell "$H" desk uniformity asks)" = 0.15 ] && ok ||
  bad "desk asks $(cell "$H" desk min asks) / $(cell "$H" desk uniformity asks)"
# the verdict of the ranges is solve's (constraints_met) for the look it wrote
v1=$(cell "$H" desk min verdict)/$(cell "$H" desk uniformity verdict)
[ "$v1" = met/met ] && ok || bad "solve met the ranges, the report says $v1"
# the worst miss at a targeted cache is solve's worst_miss_lux
w=$(sed -n 's/.*data-key="worst_miss_lux">\([^<]*\)<.*/\1/p' "$H")
close "$w" "$(mval "$s1" worst_miss_lux)" 1e-4 && ok ||
  bad "report worst_miss_lux $w, solve's $(mval "$s1" worst_miss_lux)"
# the surface row: the mean over the grey caches against 120 lx, its miss = |gives - asks|
g=$(cell "$H" grey illuminance gives); mi=$(cell "$H" grey illuminance miss)
[ "$(cell "$H" grey illuminance asks)" = 120 ] && ok ||
  bad "grey asks $(cell "$H" grey illuminance asks)"
awk -v g="$g" -v m="$mi" 'BEGIN { d = g - 120; if (d < 0) d = -d;
  exit !(g != "" && (d - m) ^ 2 < 1e-6 * (1 + d * d)) }' &&
  ok || bad "grey gives $g, missed by $mi"
# luminance = rho E / pi for the grey (rho 0.5) surface
lum=$(awk -v g="$g" 'BEGIN { printf "%.9g", 0.5 * g / 3.14159265358979 }')
close "$(cell "$H" grey luminance gives)" "$lum" 1e-5 &&
  ok || bad "grey luminance $(cell "$H" grey luminance gives) for $g lx"
expect_grep "^targets_met [0-9]+$" "$r6"
# the page with --targets in Chromium: it loads, and each grid target's figure is measure's
$LUXPAINT measure "$T/room.lpv" --look "$T/l1.ini" >"$T/measure1.txt"
if /usr/bin/python3 "$LUX_ROOT/tests/report_check.py" "$T/rep6" "$T/measure1.txt" "$T/l1.ini" \
    >"$T/check6.out" 2>&1; then ok; else bad "report_check rep6: $(cat "$T/check6.out")"; fi
grep -q 'id="targets-hook"' "$H" && bad "hook shown with --targets" || ok

# an impossible min: solve exits 4 and misses it; the report says missed, by 1e5 - Emin
{ printf '[target desk]\ngrid = desk\nmin = 100000\n'; } >"$T/t2.ini"
expect_exit 4 $LUXPAINT solve "$T/room.lpv" --targets "$T/t2.ini" -o "$T/l2.ini" --state none
expect_grep "^constraints_met no$" "$out"
q2=$(mval "$out" constraints_quantised_worst_miss_lux)
expect_exit 0 $LUXPAINT report "$T/room.lpv" --look "$T/l2.ini" -o "$T/rep7" --targets "$T/t2.ini"
expect_grep "^targets_missed 1$" "$out"
H="$T/rep7/index.html"
[ "$(cell "$H" desk min verdict)" = missed ] && ok ||
  bad "impossible min not missed: $(cell "$H" desk min verdict)"
e2=$($LUXPAINT measure "$T/room.lpv" --look "$T/l2.ini" --grid desk | sed -n 's/^emin_lux //p')
close "$(cell "$H" desk min miss)" "$(awk -v e="$e2" 'BEGIN { printf "%.9g", 100000 - e }')" 1e-5 &&
  ok || bad "min 100000 missed by $(cell "$H" desk min miss), measure gives Emin $e2"
close "$(cell "$H" desk min miss)" "$q2" 1e-5 && ok ||
  bad "min 100000 missed by $(cell "$H" desk min miss), solve's quantised worst miss $q2"

# the shipped black box: solve meets min 150 / max 600 on the performers with its own
# levels; the look it writes is rounded to the dimmers' registers and dips below 150 by a
# fraction of a lux, which the report must still count as met (as solve does)
if "$LUXBAKE" "$LUX_ROOT/scenes/blackbox/venue.ini" -o "$T/bb.lpv" --rays 64 >"$T/bbake.out" 2>&1
then
  { cat "$LUX_ROOT/scenes/blackbox/targets.ini"
    printf '\n[target range]\ngrid = performers\nmin = 150\nmax = 600\n'; } >"$T/tb.ini"
  expect_exit 0 $LUXPAINT solve "$T/bb.lpv" --targets "$T/tb.ini" -o "$T/lb.ini" --state none
  expect_grep "^constraints_met yes$" "$out"
  expect_exit 0 $LUXPAINT report "$T/bb.lpv" --look "$T/lb.ini" -o "$T/repb" --targets "$T/tb.ini"
  H="$T/repb/index.html"
  mb=$($LUXPAINT measure "$T/bb.lpv" --look "$T/lb.ini" --grid performers)
  [ "$(cell "$H" range min gives)" = "$(mval "$mb" emin_lux)" ] && ok ||
    bad "performers min gives $(cell "$H" range min gives), measure $(mval "$mb" emin_lux)"
  vb=$(cell "$H" range min verdict)/$(cell "$H" range max verdict)
  [ "$vb" = met/met ] && ok || bad "solve met the performers' range, the report says $vb"
else
  bad "luxbake blackbox: $(tail -n 3 "$T/bbake.out")"
fi

# bad targets: FILE:LINE, exit 2, no page
printf '[target d]\ngrid = nowhere\nmin = 5\n' >"$T/bad2.ini"
expect_exit 2 $LUXPAINT report "$T/room.lpv" --look "$T/look.ini" -o "$T/rep8" \
  --targets "$T/bad2.ini"
expect_grep "bad2.ini:2: unknown grid 'nowhere'" "$out"
[ ! -e "$T/rep8/index.html" ] && ok || bad "a refused report wrote index.html"
expect_exit 2 $LUXPAINT report "$T/room.lpv" --look "$T/look.ini" -o "$T/rep9" \
  --targets "$T/none.ini"
expect_grep "none.ini" "$out"
[ ! -e "$T/rep9/index.html" ] && ok || bad "a refused report wrote index.html"
it_done
