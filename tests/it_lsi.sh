# Range targets on a grid, end to end (luxbake + luxpaint solve + luxpaint measure --grid):
# a room whose floor target, solved without ranges, leaves the darkest desk point at
# 250 lx (the floor target is scaled here until it does); with `min = 300` on the desk the
# solve must meet it and the darkest point must sit at 300 (the range binds: the floor
# fit would rather have less). An impossible min exits 4 with the look still written and
# one constraint_missed line per point, whose `got` equals measure --grid's value there.
# Bad grid targets exit 2 naming FILE:LINE.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_lsi
mkdir -p "$T"
printf 'newmtl black\nKd 0 0 0\nnewmtl floor\nKd 0.2 0.2 0.2\n' >"$T/room.mtl"
{ echo "mtllib room.mtl"
  for y in 0 4; do for p in "-6 -6" "6 -6" "6 6" "-6 6"; do
    set -- $p; echo "v $1 $y $2"; done; done
  printf 'usemtl floor\nf 1 2 3\nf 1 3 4\nusemtl black\nf 5 7 6\nf 5 8 7\nf 1 5 6\nf 1 6 2\n'
  printf 'f 2 6 7\nf 2 7 3\nf 3 7 8\nf 3 8 4\nf 4 8 5\nf 4 5 1\n'; } >"$T/room.obj"
{ printf '[venue]\nname = lsiroom\nmodel = room.obj\n'
  for p in "-2.5,3,-2" "2.5,3,-2" "-2.5,3,2" "2.5,3,2" "0,3,0"; do
    n=$((${n:-0} + 1))
    printf '[luminaire L%d]\ntype = isotropic\nposition = %s\nintensity = 2500\nregister = %d\n' \
      "$n" "$p" "$n"
  done
  printf '[grid desk]\nplane = -2,-1.5 2,1.5\nheight = 0.8\nspacing = 0.5\n'; } >"$T/room.ini"
if ! "$LUXBAKE" "$T/room.ini" -o "$T/room.lpv" --rays 32 --spacing 0.6 >"$T/bake.out" 2>&1; then
  bad "luxbake: $(tail -n 3 "$T/bake.out")"; it_done; exit $?
fi
val() { printf '%s\n' "$1" | sed -n "s/^$2 //p" | head -n 1; }
floor_targets() { printf '[target floor]\nsurface = floor\nilluminance = %s\n' "$1"; }
emin_of() { # LOOK -> emin_lux of the desk
  $LUXPAINT measure "$T/room.lpv" --look "$1" --grid desk | sed -n 's/^emin_lux //p'
}

# the floor level whose solve leaves the darkest desk point at 250 lx (the solve is linear
# in the target while no level reaches a bound: two proportional steps settle it)
level=100
for step in 1 2 3; do
  floor_targets "$level" >"$T/t0.ini"
  expect_exit 0 $LUXPAINT solve "$T/room.lpv" --targets "$T/t0.ini" -o "$T/l0.ini" --state none
  e0=$(emin_of "$T/l0.ini")
  level=$(awk -v l="$level" -v e="$e0" 'BEGIN { printf "%.6f", l * 250 / e }')
done
awk -v e="$e0" 'BEGIN { exit !(e > 249.5 && e < 250.5) }' && ok ||
  bad "the solve without ranges gives $e0 at the darkest desk point, not 250"
expect_grep "^kkt_max [0-9]" "$out" # no grid targets: the NNLS solve as before

# min = 300 binds
{ floor_targets "$level"; printf '[target desk]\ngrid = desk\nmin = 300\n'; } >"$T/t1.ini"
expect_exit 0 $LUXPAINT solve "$T/room.lpv" --targets "$T/t1.ini" -o "$T/l1.ini" --state none
s1=$out
expect_grep "^constraints_met yes$" "$s1"
expect_grep "^constraints_missed 0$" "$s1"
expect_grep "^kkt_max n/a$" "$s1"
np=$($LUXPAINT measure "$T/room.lpv" --look "$T/l1.ini" --grid desk | sed -n 's/^points //p')
expect_grep "^constraints $np$" "$s1"
e1=$(emin_of "$T/l1.ini")
q=$(val "$s1" constraints_quantised_worst_miss_lux)
# the written look is quantised to the dimmers: it may dip below 300 by its stated
# quantisation miss, no further; and the range binds (darkest point at 300)
awk -v e="$e1" -v q="$q" 'BEGIN { exit !(e >= 300 - q - 1e-3 && e <= 300.05) }' && ok ||
  bad "with min = 300 the darkest desk point is $e1 (quantisation miss $q)"
awk -v q="$q" 'BEGIN { exit !(q < 0.05) }' && ok || bad "quantisation miss $q lux"
# the floor fit pays for the range: its weighted residual grows
r0=$($LUXPAINT solve "$T/room.lpv" --targets "$T/t0.ini" -o "$T/l0.ini" --state none |
     sed -n 's/^residual_weighted //p')
awk -v a="$(val "$s1" residual_weighted)" -v b="$r0" 'BEGIN { exit !(a > b) }' && ok ||
  bad "residual with the range $(val "$s1" residual_weighted) is not above $r0"

# an impossible min: exit 4, the look written, every point named with what it got
{ floor_targets "$level"; printf '[target desk]\ngrid = desk\nmin = 100000\n'; } >"$T/t2.ini"
rm -f "$T/l2.ini"
expect_exit 4 $LUXPAINT solve "$T/room.lpv" --targets "$T/t2.ini" -o "$T/l2.ini" --state none
s2=$out
[ -s "$T/l2.ini" ] && ok || bad "exit 4 without the look written"
expect_grep "^constraints_met no$" "$s2"
expect_grep "^constraints_missed $np$" "$s2"
expect_grep "cannot all hold" "$s2"
expect_grep "^constraint_missed desk point 0 min 100000 got [0-9.]+ miss_lux [0-9.]+$" "$s2"
$LUXPAINT measure "$T/room.lpv" --look "$T/l2.ini" --grid desk -o "$T/l2.csv" >/dev/null
got=$(printf '%s\n' "$s2" | sed -n 's/^constraint_missed desk point 3 min 100000 got \([^ ]*\) .*/\1/p')
csv=$(sed -n '5p' "$T/l2.csv" | cut -d, -f4)
awk -v a="$got" -v b="$csv" 'BEGIN { d = a - b; if (d < 0) d = -d; exit !(d <= 1e-4 * b) }' &&
  ok || bad "constraint_missed point 3 got $got, measure --grid row says $csv"
# the least miss: every luminaire at full
for k in 1 2 3 4 5; do
  expect_grep "^L$k = 1$" "$(cat "$T/l2.ini")"
done

# a fixture cap is as hard as the ranges: three fixtures cannot give the desk 300 lx
{ cat "$T/t1.ini"; printf '[solve]\nmax_fixtures = 3\n'; } >"$T/t3.ini"
expect_exit 4 $LUXPAINT solve "$T/room.lpv" --targets "$T/t3.ini" -o "$T/l3.ini" --state none
expect_grep "^fixtures_used 3$" "$out"
expect_grep "^constraints_met no$" "$out"
[ "$(grep -c ' = 0$' "$T/l3.ini")" = 2 ] && ok || bad "the capped look lights more than 3: $(cat "$T/l3.ini")"

# bad grid targets
printf '[target d]\ngrid = desk\nmin = 500\nmax = 300\n' >"$T/bad1.ini"
expect_exit 2 $LUXPAINT solve "$T/room.lpv" --targets "$T/bad1.ini" -o "$T/bad.ini" --state none
expect_grep "bad1.ini:1: .*above max" "$out"
printf '[target d]\ngrid = nowhere\nmin = 5\n' >"$T/bad2.ini"
expect_exit 2 $LUXPAINT solve "$T/room.lpv" --targets "$T/bad2.ini" -o "$T/bad.ini" --state none
expect_grep "bad2.ini:2: unknown grid 'nowhere'" "$out"
[ ! -e "$T/bad.ini" ] && ok || bad "a refused solve wrote bad.ini"
it_done
