# measure --grid through luxbake and luxpaint: a black room (nothing bounces) with one
# isotropic source over a work plane and a vertical band; GRID.csv rows and the stdout
# figures against I cos(theta) / d^2 computed here with awk, the look's level scaling
# them, and the bad-input exits.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_grids
mkdir -p "$T"
printf 'newmtl black\nKd 0 0 0\n' >"$T/room.mtl"
{ echo "mtllib room.mtl"; echo "usemtl black"
  for y in 0 4; do for p in "-6 -6" "6 -6" "6 6" "-6 6"; do
    set -- $p; echo "v $1 $y $2"; done; done
  printf 'f 1 2 3\nf 1 3 4\nf 5 7 6\nf 5 8 7\nf 1 5 6\nf 1 6 2\nf 2 6 7\nf 2 7 3\n'
  printf 'f 3 7 8\nf 3 8 4\nf 4 8 5\nf 4 5 1\n'; } >"$T/room.obj"
cat >"$T/room.ini" <<'INI'
[venue]
model = room.obj
[luminaire BULB]
type = isotropic
position = 0.4, 3, -0.3
intensity = 1200
[grid desk]
plane = -2,-1 2,1
height = 0.8
spacing = 0.25
[grid wall]
vertical = -1,2 1,2
height = 1..2
facing = normal
spacing = 0.5
INI
if ! "$LUXBAKE" "$T/room.ini" -o "$T/room.lpv" --rays 16 --spacing 0.5 >"$T/bake.out" 2>&1; then
  bad "luxbake: $(tail -n 3 "$T/bake.out")"; it_done; exit $?
fi
expect_grep "^grid_points 136$" "$(cat "$T/bake.out")"   # 16 x 8 + 4 x 2
printf '[look]\nBULB = 1\n' >"$T/full.ini"
printf '[look]\nBULB = 0.5\n' >"$T/half.ini"

expect_exit 0 $LUXPAINT measure "$T/room.lpv" --look "$T/full.ini" --grid desk -o "$T/desk.csv"
fig=$out
[ "$(head -n 1 "$T/desk.csv")" = "x,y,z,illuminance_lux,direct_lux,bounced_lux" ] && ok ||
  bad "GRID.csv header: $(head -n 1 "$T/desk.csv")"
# every row: E = I h / d^3 within 0.5 %, direct + bounced = E, bounced 0
r=$(awk -F, 'NR > 1 { n++; dx = 0.4 - $1; dy = 3 - $2; dz = -0.3 - $3
      d = sqrt(dx*dx + dy*dy + dz*dz); w = 1200 * dy / (d*d*d)
      e = ($4 - w) / w; if (e < 0) e = -e; if (e > worst) worst = e
      if ($6 != 0 || ($4 - $5 - $6)^2 > 1e-6 * $4^2) split_bad++
      s += w; if (lo == "" || w < lo) lo = w; if (w > hi) hi = w }
    END { printf "%d %g %d %.9g %.9g %.9g", n, worst, split_bad, s / n, lo, hi }' "$T/desk.csv")
set -- $r
[ "$1" = 128 ] && ok || bad "desk.csv has $1 rows, expected 128"
awk -v w="$2" 'BEGIN { exit !(w <= 0.005) }' && ok || bad "worst row error $2 > 0.5 %"
[ "$3" = 0 ] && ok || bad "$3 rows where direct + bounced != illuminance or bounced != 0"
em=$4; emin=$5; emax=$6
val() { printf '%s\n' "$fig" | sed -n "s/^$1 //p"; }
near() { # name got want rel
  awk -v g="$2" -v w="$3" -v r="$4" 'BEGIN { d = g - w; if (d < 0) d = -d; exit !(d <= r * w) }' &&
    ok || bad "$1 = $2, closed form $3"
}
expect_grep "^grid desk$" "$fig"
expect_grep "^points 128$" "$fig"
near em_lux "$(val em_lux)" "$em" 0.005
near emin_lux "$(val emin_lux)" "$emin" 0.005
near emax_lux "$(val emax_lux)" "$emax" 0.005
near u0 "$(val u0)" "$(awk -v a="$emin" -v b="$em" 'BEGIN { print a / b }')" 0.005
near ud "$(val ud)" "$(awk -v a="$emin" -v b="$emax" 'BEGIN { print a / b }')" 0.005
# the order of the stdout lines is the contract
[ "$(printf '%s\n' "$fig" | cut -d' ' -f1 | tr '\n' ' ')" = "grid points em_lux emin_lux emax_lux u0 ud " ] &&
  ok || bad "measure --grid lines: $fig"

# a look at half level halves every figure; without --grid every grid is printed
expect_exit 0 $LUXPAINT measure "$T/room.lpv" --look "$T/half.ini" --grid desk
near "em_lux at half" "$(printf '%s\n' "$out" | sed -n 's/^em_lux //p')" \
  "$(awk -v e="$em" 'BEGIN { print e / 2 }')" 0.005
expect_exit 0 $LUXPAINT measure "$T/room.lpv" --look "$T/full.ini"
expect_grep "^grid desk$" "$out"
expect_grep "^grid wall$" "$out"
[ "$(printf '%s\n' "$out" | grep -c '^points ')" = 2 ] && ok || bad "two grids expected: $out"
# the wall band faces up x (P1 - P0) = y x +x = -z, towards the bulb: E = I (zb - z) . -1 / d^3
expect_exit 0 $LUXPAINT measure "$T/room.lpv" --look "$T/full.ini" --grid wall -o "$T/wall.csv"
[ "$(wc -l <"$T/wall.csv")" = 9 ] && ok || bad "wall.csv: $(wc -l <"$T/wall.csv") lines"
w=$(awk -F, 'NR > 1 { dx = 0.4 - $1; dy = 3 - $2; dz = -0.3 - $3; d = sqrt(dx*dx + dy*dy + dz*dz)
      w = 1200 * (-dz) / (d*d*d); e = ($4 - w) / w; if (e < 0) e = -e; if (e > worst) worst = e
      if ($2 < 1 || $2 > 2 || $3 != 2) off++ }
    END { printf "%g %d", worst, off }' "$T/wall.csv")
set -- $w
awk -v w="$1" 'BEGIN { exit !(w <= 0.005) }' && ok || bad "wall: worst row error $1 > 0.5 %"
[ "$2" = 0 ] && ok || bad "wall: $2 points off the band"

# CIE 171 test case through the command line: 10 000 lm at the centre of a closed 4 m
# cube of reflectance 0.5; the floor grid's Em is the floor's mean, Phi/A / (1 - rho) =
# 208.33 lx, within 1 %
printf 'newmtl grey\nKd 0.5 0.5 0.5\n' >"$T/cube.mtl"
{ echo "mtllib cube.mtl"; echo "usemtl grey"
  for y in 0 4; do for p in "-2 -2" "2 -2" "2 2" "-2 2"; do
    set -- $p; echo "v $1 $y $2"; done; done
  printf 'f 1 2 3\nf 1 3 4\nf 5 7 6\nf 5 8 7\nf 1 5 6\nf 1 6 2\nf 2 6 7\nf 2 7 3\n'
  printf 'f 3 7 8\nf 3 8 4\nf 4 8 5\nf 4 5 1\n'; } >"$T/cube.obj"
printf '[venue]\nmodel = cube.obj\n[material grey]\nreflectance = 0.5\n[luminaire BULB]\ntype = isotropic\nposition = 0, 2, 0\nflux = 10000\n[grid floor]\nplane = -2,-2 2,2\nheight = 0\nspacing = 0.2\n' >"$T/cube.ini"
if "$LUXBAKE" "$T/cube.ini" -o "$T/cube.lpv" --rays 256 --spacing 0.4 >"$T/cube.out" 2>&1; then
  expect_exit 0 $LUXPAINT measure "$T/cube.lpv" --look "$T/full.ini" --grid floor
  expect_grep "^points 400$" "$out"
  near "CIE 171 floor em_lux" "$(printf '%s\n' "$out" | sed -n 's/^em_lux //p')" 208.3333 0.01
else
  bad "luxbake cube: $(tail -n 3 "$T/cube.out")"
fi

# bad input
expect_exit 2 $LUXPAINT measure "$T/room.lpv" --look "$T/full.ini" --grid nosuch
expect_grep "no grid named 'nosuch'" "$out"
expect_exit 1 $LUXPAINT measure "$T/room.lpv" --look "$T/full.ini" -o "$T/both.csv"
[ ! -e "$T/both.csv" ] && ok || bad "a refused measure wrote both.csv"
expect_exit 3 $LUXPAINT measure "$T/room.lpv" --look "$T/full.ini" --grid desk \
  -o "$T/no/such/dir/x.csv"
printf '[look]\nNOBODY = 1\n' >"$T/bad.ini"
expect_exit 2 $LUXPAINT measure "$T/room.lpv" --look "$T/bad.ini" --grid desk
printf '[venue]\nmodel = room.obj\n[luminaire B]\ntype = isotropic\nposition = 0, 3, 0\nintensity = 10\n[grid g]\nplane = 0,0 1\nheight = 1\n' >"$T/badgrid.ini"
expect_exit 2 "$LUXBAKE" "$T/badgrid.ini" -o "$T/badgrid.lpv"
expect_grep "badgrid.ini:8: .*plane" "$out"
[ ! -e "$T/badgrid.lpv" ] && ok || bad "a refused bake wrote badgrid.lpv"
it_done
