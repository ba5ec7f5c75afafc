# render, paint and measure on a shipped venue baked by luxbake (a failed bake is a
# failure): exit statuses for bad input, a preview of every mode, and the paint ->
# solve -> measure loop (the painted spot's luminance moves to the painted value). The fixture-based checks against closed forms are in
# tests/test_render_cli.c.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_render
mkdir -p "$T"
venue=$T/meeting.lpv
if ! "$LUXBAKE" "$LUX_ROOT/scenes/meeting/venue.ini" -o "$venue" --rays 64 >"$T/bake.out" 2>&1; then
  bad "luxbake could not bake the meeting room: $(tail -n 1 "$T/bake.out")"
  it_done
  exit $?
fi

# bad input
expect_exit 2 $LUXPAINT render "$venue" --view nowhere -o "$T/x.png"
expect_grep "nowhere" "$out"
expect_exit 2 $LUXPAINT render "$venue" --view door --size 0x100 -o "$T/x.png"
expect_exit 1 $LUXPAINT render "$venue" --view door --mode error -o "$T/x.png"
[ ! -e "$T/x.png" ] && ok || bad "a failed render left $T/x.png"

# the renderer lives in the venue's one arena, sized before loading: a size whose buffers
# exceed the meeting room's 256 MiB budget is refused up front (exit 4), nothing written
expect_exit 4 $LUXPAINT render "$venue" --view door --size 16000x9000 -o "$T/big.png"
expect_grep "needs [0-9.]+ MiB, budget is 256.0 MiB" "$out"
[ ! -e "$T/big.png" ] && ok || bad "an over-budget render left $T/big.png"

# every mode that needs no targets, small
for m in lit caches albedo; do
  expect_exit 0 $LUXPAINT render "$venue" --view door --size 160x90 --mode $m -o "$T/$m.png"
done
expect_exit 0 $LUXPAINT render "$venue" --view door --size 160x90 -o "$T/lit.pfm"
expect_grep "^surface_pixels [1-9]" "$out"

# a painted image of the wrong size
expect_exit 0 $LUXPAINT render "$venue" --view door --size 40x30 --mode albedo -o "$T/small.png"
cp "$LUX_ROOT/scenes/meeting/targets.ini" "$T/targets.ini"
expect_exit 2 $LUXPAINT paint "$venue" --view door --png "$T/small.png" --targets "$T/targets.ini"

# paint -> solve -> measure at the painted spot: a spot on the table top under a dim look
# (every panel at 0.3), painted twice as bright, with no other target competing for the
# light; the panels can give it (at full they give more than 3x the dim light).
printf '; only the painted stroke\n' >"$T/targets.ini"
{ echo "[look]"; for k in 1 2 3 4 5 6; do echo "PANEL$k = 0.3"; done; } >"$T/dim.ini"
# (--direct cache: the caches' light, as the solve sees it; per-pixel direct light at this
# size takes many minutes under softpipe in the aarch64 run)
expect_exit 0 $LUXPAINT render "$venue" --look "$T/dim.ini" --view door --probe 640,400 \
  --direct cache -o "$T/before.png"
pt=$(printf '%s\n' "$out" | sed -n 's/^probe_point //p')
nm=$(printf '%s\n' "$out" | sed -n 's/^probe_normal //p')
before=$(printf '%s\n' "$out" | sed -n 's/^probe_luminance_cdm2 //p')
if [ -z "$pt" ] || [ "$pt" = none ]; then
  bad "no surface at pixel 640,400 of view door"
else
  want=$(awk -v b="$before" 'BEGIN { printf "%g", (b > 1 ? 2 * b : 60) }')
  expect_exit 0 $LUXPAINT paint "$venue" --view door --stroke "640,400,40,$want" \
    --targets "$T/targets.ini" --look "$T/dim.ini"
  expect_grep "^caches [1-9]" "$out"
  # the dim look is the current light: what caches the stroke does not touch aim at
  $LUXPAINT solve "$venue" --targets "$T/targets.ini" --look "$T/dim.ini" -o "$T/look.ini" \
    >"$T/solve.out" 2>&1
  rc=$?
  if [ "$rc" -ne 0 ] && [ "$rc" -ne 4 ]; then
    bad "solve exited $rc: $(tail -n 2 "$T/solve.out")"
  else
    expect_exit 0 $LUXPAINT measure "$venue" --look "$T/look.ini" --at "$pt" --normal "$nm"
    after=$(printf '%s\n' "$out" | sed -n 's/^luminance_cdm2 //p')
    # the painted spot moved at least half way from where it was towards the painted value
    if awk -v a="$after" -v b="$before" -v w="$want" \
        'BEGIN { d0 = w - b; d1 = w - a; if (d0 < 0) d0 = -d0; if (d1 < 0) d1 = -d1;
                 exit !(d1 <= 0.5 * d0) }'; then ok; else
      bad "painted $want cd/m2 at $pt: before $before, after solve $after"
    fi
  fi
fi
# several strokes after one --stroke (DESIGN.md's "--stroke X,Y,R,L [...]"): one section,
# each stroke on its own line, in order
printf '; strokes only\n' >"$T/multi.ini"
expect_exit 0 $LUXPAINT paint "$venue" --view door --stroke 600,380,20,30 700,420,25,35 \
  --targets "$T/multi.ini" --name two
expect_grep '^strokes 2$' "$out"
got=$(sed -n 's/^stroke = //p' "$T/multi.ini" | tr '\n' ' ')
[ "$got" = "600,380,20,30 700,420,25,35 " ] && ok || bad "strokes written: '$got'"
it_done
