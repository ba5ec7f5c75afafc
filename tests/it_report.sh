# luxpaint report: a grey room with two luminaires (one with watts =), a work plane, a
# vertical band and a view, baked by luxbake; the page opened in headless Chromium through
# Selenium (tests/report_check.py: no missing resource, every grid figure equal to
# measure --grid's, levels equal to the look's), the targets hook and the solve-output
# table, and bad input leaving no page behind.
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
it_done
