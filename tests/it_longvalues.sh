# Values of any length in venue.ini: a hand-placed rig of 300 points in [candidates],
# once on one line (about 6 KB) and once continued on indented lines (with a blank line
# and a comment among them), baked by luxbake; luxpaint plan with every candidate at full
# lists each at the position written, in both layouts; a bad point deep in the list is
# exit 2 naming venue.ini and the key's line.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_longvalues
rm -rf "$T"; mkdir -p "$T"
. "$LUX_ROOT/tests/room.sh"
write_room "$T" 6 4 6 0.3 0.6
n=300
# point i: x = 0.2 + 0.018 i, y = 3.9, z = 0.3 + 0.017 i (inside the room, all distinct)
awk -v n=$n 'BEGIN { for (i = 0; i < n; i++) printf "%.3f,3.9,%.3f\n", 0.2 + 0.018 * i, 0.3 + 0.017 * i }' \
  >"$T/points.txt"
one=$(paste -sd';' "$T/points.txt" | sed 's/;/; /g')
cont=$(awk 'NR > 1 && NR % 12 == 1 { printf "\n    " } NR == 37 { printf "\n\n  ; the upstage bar\n    " }
            NR > 1 && NR % 12 != 1 { printf "; " } { printf "%s", $0 } NR % 24 == 0 { printf ";" }' \
  "$T/points.txt")
venue() { # FILE POINTS
  printf '[venue]\nname = rig\nmodel = room.obj\n[bake]\nrays = 8\nspacing = 1\n[candidates rig]\npoints = %s\ntype = isotropic\nintensity = 100\n' \
    "$2" >"$1"
}
venue "$T/one.ini" "$one"
venue "$T/cont.ini" "$cont"
[ "$(wc -c <"$T/one.ini")" -gt 4000 ] && ok || bad "the one-line list is short: $(wc -c <"$T/one.ini") bytes"
[ "$(wc -l <"$T/cont.ini")" -gt 30 ] && ok || bad "the continued list is on few lines"
awk -v n=$n 'BEGIN { print "[look]"; for (i = 0; i < n; i++) printf "rig.%03d = 1\n", i }' >"$T/all.ini"
for lay in one cont; do
  expect_exit 0 "$LUXBAKE" "$T/$lay.ini" -o "$T/$lay.lpv"
  expect_exit 0 $LUXPAINT info "$T/$lay.lpv"
  expect_grep "^luminaires $n$" "$out"
  expect_exit 0 $LUXPAINT plan "$T/$lay.lpv" --look "$T/all.ini" -o "$T/$lay.csv"
  # every written point is a fixture's position (plan: name,type,x,y,z,...; 3 decimals)
  got=$(awk -F, 'NR > 1 { print $3 "," $4 "," $5 }' "$T/$lay.csv" | sort)
  want=$(awk -F, '{ printf "%.3f,%.3f,%.3f\n", $1, $2, $3 }' "$T/points.txt" | sort)
  [ "$got" = "$want" ] && ok || bad "$lay: plan positions differ from the points written"
done
# a bad point in the middle (the 150th loses its y): the key's line (8) in both layouts
for lay in one cont; do
  awk '{ sub(/2\.882,3\.9,/, "2.882,,"); print }' "$T/$lay.ini" >"$T/bad-$lay.ini"
  cmp -s "$T/$lay.ini" "$T/bad-$lay.ini" && bad "$lay: no point was broken"
  expect_exit 2 "$LUXBAKE" "$T/bad-$lay.ini" -o "$T/bad.lpv"
  expect_grep "bad-$lay.ini:8: .*expected points x, y, z" "$out"
  [ ! -e "$T/bad.lpv" ] && ok || bad "a refused venue wrote bad.lpv"
done
it_done
