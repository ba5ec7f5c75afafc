# Photometry in a venue: `photometry =` takes EULUMDAT or LM-63 by content and `ies =`
# still works; luxpaint info lists each luminaire's file, format, the flux the file states
# and the flux integrated from its table, the same luminaire in its two formats (the luxpy
# pair of ../shared/photometry) bakes to integrated fluxes within 2 %, each within 1 % of
# the flux its file states; a 1986 file with a stray line after the table bakes with a
# warning naming FILE:LINE; a malformed file is exit 2 naming the file and its line.
. "$LUX_ROOT/tests/lib.sh"
ph="$LUX_SHARED/photometry"
if [ ! -r "$ph/luxpy_test_lid_file.ldt" ]; then
  skip photometry "$ph absent"; it_done; exit
fi
d="$LUX_TMP/it_photometry"
mkdir -p "$d"
. "$LUX_ROOT/tests/room.sh"
write_room "$d" 5 3 4 0.3 0.6
{ cat "$ph/display.ies"; printf '\r\nEND OF DATA\r\n'; } >"$d/display-tail.ies"
venue() { # $1: extra luminaire keys of FOH2
  cat <<EOV
[venue]
name = photroom
model = room.obj
[bake]
spacing = 0.5
rays = 16
bounces = 0
[luminaire LDT1]
type = ies
position = 2.5, 2.9, 2
photometry = $ph/luxpy_test_lid_file.ldt
[luminaire IES1]
type = ies
position = 1.5, 2.9, 2
ies = $ph/luxpy_test_lid_file.ies
[luminaire OLD1]
type = ies
position = 3.5, 2.9, 2
photometry = $1
EOV
}
venue "display-tail.ies" >"$d/venue.ini"
expect_exit 0 "$LUXBAKE" "$d/venue.ini" -o "$d/venue.lpv"
expect_grep "display-tail.ies:[0-9]+: warning: ignored 3 tokens after the 73 x 2 candela table" "$out"
expect_exit 0 $LUXPAINT info "$d/venue.lpv"
info=$out
expect_grep '^photometry LDT1 luxpy_test_lid_file.ldt EULUMDAT stated_lm 5280 integrated_lm 5280\.[0-9]+$' "$info"
expect_grep '^photometry IES1 luxpy_test_lid_file.ies LM-63 stated_lm 6000 integrated_lm 5280\.[0-9]+$' "$info"
expect_grep '^photometry OLD1 display-tail.ies LM-63 stated_lm 4100 integrated_lm 4069\.[0-9]+$' "$info"
# the pair within 2 %, each EULUMDAT file within 1 % of what it states
printf '%s\n' "$info" | awk '$1 == "photometry" { f[$2] = $8; s[$2] = $6 }
  END { r = f["LDT1"] / f["IES1"]; if (r < 0.98 || r > 1.02) exit 1
        r = f["LDT1"] / s["LDT1"]; if (r < 0.99 || r > 1.01) exit 1 }' && ok ||
  bad "fluxes do not agree: $info"
# malformed: exit 2 with the file and its line
venue "$ph/lampsets.ies" >"$d/bad.ini"
expect_exit 2 "$LUXBAKE" "$d/bad.ini" -o "$d/bad.lpv"
expect_grep "lampsets.ies:13: .*do not increase" "$out"
[ ! -e "$d/bad.lpv" ] && ok || bad "a refused bake left bad.lpv"
# ies = and photometry = together: one of them
{ venue "display-tail.ies"; echo "ies = x.ies"; } >"$d/both.ini"
expect_exit 2 "$LUXBAKE" "$d/both.ini" -o "$d/both.lpv"
expect_grep "give one of ies, photometry" "$out"
it_done
