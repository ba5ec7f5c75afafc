# The demo job's runtime half (`luxpaint demo`, what `make demo` runs after baking) on the
# black box: exit 0, the three pictures, every register read back equal to its level
# through the luminaire's dimmer law (linear: round(10000 L); square: round(10000 sqrt L)),
# and the look it promises measured at the surfaces: the pool brighter than the wash it
# started from and than its surround, the cyc bluer than the pool.
. "$LUX_ROOT/tests/lib.sh"
T=$LUX_TMP/it_demo
mkdir -p "$T"
if [ "$MODE" = arm ]; then
  # the demo runs its steps as children of the same executable: under qemu-user an
  # aarch64 child cannot be started without binfmt_misc, which this machine lacks
  skip it_demo "the demo's child processes cannot start under qemu-user"
  it_done
  exit $?
fi
venue=$T/blackbox.lpv
if ! "$LUXBAKE" "$LUX_ROOT/scenes/blackbox/venue.ini" -o "$venue" --rays 64 >"$T/bake.out" 2>&1; then
  bad "luxbake could not bake the black box: $(tail -n 1 "$T/bake.out")"
  it_done
  exit $?
fi
# --port 0: the rack listens where the kernel puts it (no port picked here can collide)
expect_exit 0 $LUXPAINT demo "$venue" --targets "$LUX_ROOT/scenes/blackbox/targets.ini" \
  --out "$T" --view stage --stroke 640,520,60,70 --fade 0.3 --port 0
log=$out
for p in before after error; do
  [ -s "$T/$p.png" ] && ok || bad "no $T/$p.png"
  # PNG signature, then IHDR width 1280 (0x500) and height 720 (0x2d0)
  hdr=$(od -An -tx1 -N24 "$T/$p.png" 2>/dev/null | tr -d ' \n')
  [ "$hdr" = "89504e470d0a1a0a0000000d4948445200000500000002d0" ] && ok ||
    bad "$p.png is not a 1280x720 PNG: $hdr"
done
expect_grep '^confirmed 40$' "$log"
expect_grep '^unconfirmed 0$' "$log"

# the read-back table against the dimmer laws in the venue's patch
laws=$(awk '/^\[luminaire /{n=$2; sub(/\]/, "", n)} /^curve *=/{print n, $3}' \
  "$LUX_ROOT/scenes/blackbox/venue.ini")
rows=$(printf '%s\n' "$log" | awk '/^luminaire +level/{t=1; next} t && NF==5')
nrows=$(printf '%s\n' "$rows" | grep -c .)
[ "$nrows" -eq 40 ] && ok || bad "read-back table has $nrows rows, expected 40: $log"
wrong=$(printf '%s\n%s\n%s\n' "$laws" "---" "$rows" | awk '
  $0 == "---" {body = 1; next}
  NF == 0 {next}
  !body {law[$1] = $2; next}
  {
    L = $2; want = (law[$1] == "square") ? sqrt(L) * 10000 : L * 10000
    if (law[$1] != "square" && law[$1] != "linear") { print $1 " has law " law[$1]; next }
    # the table prints L to 4 places: allow that rounding through the law
    tol = (law[$1] == "square" && L > 0) ? 0.5 + 0.00005 * 10000 / (2 * sqrt(L)) : 0.5 + 0.5
    d = $5 - want; if (d < 0) d = -d
    if (d > tol) print $1 " level " L " read back " $5 " want " want
  }')
[ -z "$wrong" ] && ok || bad "registers differ from their levels: $wrong"

# the look, measured at the surfaces (lux)
lux_at() { # LOOK X,Y,Z NX,NY,NZ -> "Y R G B"
  $LUXPAINT measure "$venue" --look "$1" --at "$2" --normal "$3" |
    awk '/^illuminance_lux/{y=$2} /^illuminance_rgb/{r=$2; g=$3; b=$4} END{print y, r, g, b}'
}
pool=$(lux_at "$T/demo-look.ini" 0,0,-2 0,1,0)
wash=$(lux_at "$T/demo-before.ini" 0,0,-2 0,1,0)
side=$(lux_at "$T/demo-look.ini" 4.5,0,-2 0,1,0)
cyc=$(lux_at "$T/demo-look.ini" -4.5,3,-7.5 0,0,1)
echo "demo look: pool $pool, wash at the pool $wash, stage side $side, cyc $cyc (Y R G B lux)" >&2
printf '%s %s\n' "$pool" "$wash" | awk '{exit !($1 > 1.5 * $5 && $1 > 400)}' && ok ||
  bad "the pool ($pool) is not well above the wash it started from ($wash)"
printf '%s %s\n' "$pool" "$side" | awk '{exit !($1 > 3 * $5)}' && ok ||
  bad "the pool ($pool) does not stand out from its surround ($side)"
printf '%s %s\n' "$cyc" "$pool" | awk '{exit !($4 / $2 > 1.3 * $8 / $6)}' && ok ||
  bad "the cyc ($cyc) is not bluer than the pool ($pool)"
# the contract form, `luxpaint demo VENUE.lpv`: no targets file beside the venue, so one
# stroke in the middle of the venue's first view; the painted spot gets brighter than the
# wash it was painted over, and every register is confirmed
D=$T/bare
rm -rf "$D"
mkdir -p "$D"
cp "$venue" "$D/venue.lpv"
expect_exit 0 $LUXPAINT demo "$D/venue.lpv" --port 0 --fade 0.2
log2=$out
expect_grep '^demo: view stage; targets none \(the strokes only\); 1 stroke$' "$log2"
expect_grep '^confirmed 40$' "$log2"
expect_grep 'no error view' "$log2"
[ -s "$D/before.png" ] && [ -s "$D/after.png" ] && [ ! -e "$D/error.png" ] && ok ||
  bad "bare demo pictures: $(ls "$D")"
# the stroke (640,432, r 60, 80 cd/m2) in the stage view lands on the stage floor near
# (0, 0, -1.3): its luminance moves at least a third of the way from the wash's to 80
lum_at() { # LOOK X,Y,Z NX,NY,NZ -> cd/m2
  $LUXPAINT measure "$D/venue.lpv" --look "$1" --at "$2" --normal "$3" |
    awk '/^luminance_cdm2/{print $2}'
}
spot=$(lum_at "$D/demo-look.ini" 0,0,-1.3 0,1,0)
spot0=$(lum_at "$D/demo-before.ini" 0,0,-1.3 0,1,0)
echo "bare demo: painted spot $spot cd/m2, under the wash $spot0, painted 80" >&2
printf '%s %s\n' "$spot" "$spot0" | awk '{exit !($1 > $2 + (80 - $2) / 3)}' && ok ||
  bad "the painted spot ($spot cd/m2) did not move towards 80 from the wash ($spot0)"
# and with targets.ini beside the venue, the demo takes it
cp "$LUX_ROOT/scenes/blackbox/targets.ini" "$D/targets.ini"
expect_exit 0 $LUXPAINT demo "$D/venue.lpv" --port 0 --fade 0.2
expect_grep "^demo: view stage; targets $D/targets.ini; 0 strokes$" "$out"
[ -s "$D/error.png" ] && ok || bad "no error view with targets beside the venue"
it_done
