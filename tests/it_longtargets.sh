# Values of any length in a targets file, on the shipped meeting room (baked here): one
# [target] naming many surfaces (every group of the room but the table top, each name
# several times: 49 names, past the old 16 and the old 196-byte line), written on one
# line, continued on indented lines (with a blank line and a comment among them), and as
# repeated surface = keys. luxpaint solve gives the same look and figures all three ways,
# with every cache of the room targeted (the names cover every group); a bad name deep in the continued list is exit 2 naming the
# file and the key's line, with no look written.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_longtargets
rm -rf "$T"; mkdir -p "$T"
venue=$T/meeting.lpv
if ! "$LUXBAKE" "$LUX_ROOT/scenes/meeting/venue.ini" -o "$venue" --rays 64 --spacing 0.5 \
    >"$T/bake.out" 2>&1; then
  bad "luxbake could not bake the meeting room: $(tail -n 1 "$T/bake.out")"
  it_done; exit $?
fi
names="wall_east wall_north wall_south wall_west ceiling floor table_legs"
list=""; for r in 1 2 3 4 5 6 7; do for n in $names; do list="$list $n"; done; done
set -- $list
[ $# -eq 49 ] && ok || bad "the list has $# names, not 49"
head='[meta]\nvenue = Meeting room\n[target table]\nsurface = table_top\nilluminance = 500\n[target room]\n'
tail='illuminance = 150\nimportance = 0.2\n'
one=$(printf '%s\n' $list | paste -sd, - | sed 's/,/, /g')
printf "$head"'surface = %s\n'"$tail" "$one" >"$T/one.ini"
# continued: 7 names a line, the first lines ending in ',' and the later ones not (a line
# break separates names too), a blank line and a comment among them
cont=$(printf '%s\n' $list | awk 'NR > 1 && NR % 7 == 1 { printf (NR < 22 ? ",\n    " : "\n    ") }
  NR == 29 { printf "\n  ; the far walls again\n    " } NR % 7 != 1 { printf ", " } { printf "%s", $0 }')
printf "$head"'surface = %s\n'"$tail" "$cont" >"$T/cont.ini"
{ printf "$head"; for n in $list; do printf 'surface = %s\n' "$n"; done; printf "$tail"; } \
  >"$T/rep.ini"
[ "$(sed -n 7p "$T/one.ini" | wc -c)" -gt 250 ] && ok ||
  bad "the one-line list is short: $(sed -n 7p "$T/one.ini" | wc -c) bytes"
[ "$(wc -l <"$T/cont.ini")" -gt 9 ] && ok || bad "the continued list is on few lines"
for lay in one cont rep; do
  expect_exit 0 $LUXPAINT solve "$venue" --targets "$T/$lay.ini" -o "$T/$lay.look" --state none
  printf '%s\n' "$out" >"$T/$lay.out"
done
cmp -s "$T/one.look" "$T/rep.look" && ok || bad "one line and repeated keys give other looks"
cmp -s "$T/cont.look" "$T/rep.look" && ok || bad "continued lines and repeated keys give other looks"
# the same figures printed too (residuals, E_SNR), the times aside
for lay in one cont; do
  a=$(grep -v '_ms' "$T/$lay.out"); b=$(grep -v '_ms' "$T/rep.out")
  [ "$a" = "$b" ] && ok || bad "$lay: solve printed other figures than with repeated keys"
done
# the two targets name every group of the room: every cache is targeted (info's count),
# the table's alone fewer, and dropping the room target changes the look
expect_exit 0 $LUXPAINT info "$venue"
caches=$(printf '%s\n' "$out" | awk '$1 == "caches" { print $2 }')
expect_grep "^targeted_caches $caches$" "$(cat "$T/rep.out")"
printf "$head" | sed '$d' >"$T/table.ini"
expect_exit 0 $LUXPAINT solve "$venue" --targets "$T/table.ini" -o "$T/table.look" --state none
tc=$(printf '%s\n' "$out" | awk '$1 == "targeted_caches" { print $2 }')
[ -n "$tc" ] && [ "$tc" -gt 0 ] && [ "$tc" -lt "$caches" ] && ok ||
  bad "the table alone targets '$tc' of $caches caches"
cmp -s "$T/table.look" "$T/rep.look" && bad "the room target changed nothing" || ok
# a bad name deep in the continued list (on its fifth line): the key's line (7), exit 2
awk '{ if (!done && /^    / && ++k == 5) { sub(/ceiling/, "cieling"); done = 1 } print }' \
  "$T/cont.ini" >"$T/bad.ini"
cmp -s "$T/cont.ini" "$T/bad.ini" && bad "no name was broken"
rm -f "$T/bad.look"
expect_exit 2 $LUXPAINT solve "$venue" --targets "$T/bad.ini" -o "$T/bad.look" --state none
expect_grep "bad.ini:7: .*unknown surface 'cieling'" "$out"
[ ! -e "$T/bad.look" ] && ok || bad "a refused targets file wrote bad.look"
it_done
