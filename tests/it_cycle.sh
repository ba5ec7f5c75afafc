# The cycle test's second method through the commands (issue 13: "the levels equal those
# the separate commands produce for the same strokes"): `test_render_cycles --commands DIR`
# drives one engine through its cycles of stroke -> solve -> render -> push, each stroke a
# real paint stroke (X, Y, R, L on the venue's view) relit through the engine's painter
# (core/engine.h engine_paint_section over render/rpaint.c's G-buffer), and leaves in DIR the
# venue both its engines started from, the strokes as [paint] sections of a targets file
# (in cycle order, every figure a float written back exactly; [solve] mu %.17g) and its
# levels; then `luxpaint solve DIR/venue.lpv --targets DIR/targets.ini --state none` must
# write a look whose every level is the engine's level quantised to its dimmer
# (core/engine.c engine_quantise), exactly. Why exactly: the command paints the same strokes
# through the same entry (core/engine.c engine_paint runs each section through
# engine_paint_section -> core/paint.c paint_apply -> paint_stroke_apply), from the same
# dark start (painter_reset with no light), in the same order, so the importance history
# decays the same way, over the same G-buffer (the view's own size, the same renderer), and
# ends as the test's strokes do (core/paint.c paint_commit), painted caches white targets
# of their new illuminance and importance: the targets are the engine's, bit for bit. It then solves that problem cold;
# the problem is strictly convex (mu > 0), so its levels equal the engine's warm ones to
# rounding (the test holds the cold engine to 1e-6 and measures about 1e-14). Only a level
# within 1e-6 of a register's rounding boundary may land on the neighbouring register, and
# the levels file says which two registers those are. Under qemu the test runs its 20 small
# cycles. `luxpaint paint` writes the same sections from the strokes (each relit on the
# view, so none covers nothing), and solve reads the file it wrote.
. "$LUX_ROOT/tests/lib.sh"

bin=$(printf '%s\n' "$LUXPAINT" | awk '{print $NF}')
cyc="$(dirname "$(dirname "$bin")")/tests/test_render_cycles"
d="$LUX_TMP/it_cycle"
rm -rf "$d"; mkdir -p "$d"
if [ ! -x "$cyc" ] || ! env LUX_TMP="$d" $RUNNER "$cyc" --commands "$d" >"$d/cycles.out" 2>&1; then
  bad "test_render_cycles --commands failed ($cyc): $(tail -5 "$d/cycles.out")"
  it_done; exit $?
fi
for f in venue.lpv targets.ini levels.txt; do
  [ -s "$d/$f" ] && ok || bad "test_render_cycles --commands did not write $f"
done
[ "$(grep -c '^stroke = ' "$d/targets.ini")" -ge 20 ] &&
  [ "$(grep -c '^\[paint ' "$d/targets.ini")" -ge 1 ] && ok ||
  bad "the test wrote too few strokes: $(cat "$d/targets.ini")"
# `luxpaint paint` relights each section's strokes on the view and writes the same
# sections: the file it builds is the test's to the byte
sed -n '1,2p' "$d/targets.ini" >"$d/painted.ini"
for sec in $(sed -n 's/^\[paint \(.*\)\]$/\1/p' "$d/targets.ini"); do
  strokes=$(awk -v s="[paint $sec]" '$0 == s { on = 1; next } /^\[/ { on = 0 }
    on && $1 == "stroke" { printf "%s ", $3 }' "$d/targets.ini")
  expect_exit 0 $LUXPAINT paint "$d/venue.lpv" --view cycle --name "$sec" --stroke $strokes \
    --targets "$d/painted.ini"
done
cmp -s "$d/painted.ini" "$d/targets.ini" && ok ||
  bad "luxpaint paint wrote other sections: $(diff "$d/painted.ini" "$d/targets.ini" | head -5)"
expect_exit 0 $LUXPAINT solve "$d/venue.lpv" --targets "$d/painted.ini" -o "$d/look.ini" \
  --state none
expect_grep '^mu_source targets file$' "$out"
# name = level lines of the look against the levels file, luminaire by luminaire
res=$(awk '
  FNR == NR { q[$1] = $3; lo[$1] = $4; hi[$1] = $5; n++; next }
  /^\[look\]/ { inlook = 1; next }
  /^\[/ { inlook = 0 }
  inlook && $2 == "=" {
    seen++; v = $3 + 0; name = $1
    if (!(name in q)) { print "the look names " name ", the engine has no such luminaire"; bad++; next }
    d = v - q[name]; if (d < 0) d = -d
    if (d <= 1e-12) { exact++; next }
    dl = v - lo[name]; if (dl < 0) dl = -dl
    dh = v - hi[name]; if (dh < 0) dh = -dh
    if (dl <= 1e-12 || dh <= 1e-12) { edge++; next }
    printf "%s: the command gives %.9g, the engine %.9g\n", name, v, q[name]; bad++
  }
  END { if (seen != n) { printf "the look has %d levels, the engine %d\n", seen, n; bad++ }
        printf "exact %d edge %d bad %d of %d\n", exact, edge, bad, n }
' "$d/levels.txt" "$d/look.ini")
echo "it_cycle: $res" | tail -1
printf '%s\n' "$res" | grep -q ' bad 0 of ' && ok || bad "levels differ: $res"
# a level not 0 or 1, so the comparison is not only of the bounds
awk '$2 > 0.001 && $2 < 0.999 { k++ } END { exit k > 0 ? 0 : 1 }' "$d/levels.txt" && ok ||
  bad "every level is at a bound: $(cat "$d/levels.txt")"
it_done
