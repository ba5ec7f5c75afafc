# Crisp light end to end on a baked box room lit by one large Lambertian panel (area
# source), where light is smooth so the caches are accurate: at several pixels the
# per-pixel render (direct + bounced), the cache-only render (--direct cache) and
# `measure` at the pixel's surface point agree within 2 %; measure's parts add up.
. "$LUX_ROOT/tests/lib.sh"
. "$LUX_ROOT/tests/room.sh"
T=$LUX_TMP/it_direct
mkdir -p "$T"
write_room "$T" 4 3 4 0.5 0.7
cat >"$T/venue.ini" <<INI
[venue]
name = panel box
model = room.obj
unit = m
up = y
memory = 64M
[bake]
spacing = 0.2
rays = 256
bounces = auto
[luminaire PANEL]
type = area
position = 2, 2.9, 2
aim = 2, 0, 2
size = 2, 2
luminance = 3000
[view inside]
eye = 2, 1.6, 0.2
target = 2, 0.6, 3
fov = 70
INI
venue=$T/box.lpv
if ! "$LUXBAKE" "$T/venue.ini" -o "$venue" >"$T/bake.out" 2>&1; then
  bad "luxbake: $(tail -n 1 "$T/bake.out")"; it_done; exit $?
fi
printf '[look]\nPANEL = 1\n' >"$T/look.ini"
# within 2 %: |a - b| <= 0.02 max(a, b)
close() { awk -v a="$1" -v b="$2" 'BEGIN { m = a > b ? a : b; d = a - b; if (d < 0) d = -d;
  exit !(m > 0 && d <= 0.02 * m) }'; }
val() { printf '%s\n' "$2" | awk -v k="$1" '$1 == k { print $2 }'; }
for px in 160,90 80,125 240,125 160,162 50,75; do
  expect_exit 0 $LUXPAINT render "$venue" --look "$T/look.ini" --view inside --size 320x180 --probe $px -o "$T/p.png"
  pix=$(val probe_luminance_cdm2 "$out"); pt=$(val probe_point "$out"); nr=$(val probe_normal "$out")
  expect_grep "^direct pixel" "$out"
  expect_exit 0 $LUXPAINT render "$venue" --look "$T/look.ini" --view inside --size 320x180 --direct cache --probe $px -o "$T/c.png"
  cac=$(val probe_luminance_cdm2 "$out")
  expect_exit 0 $LUXPAINT measure "$venue" --look "$T/look.ini" --at "$pt" --normal "$nr"
  mea=$(val luminance_cdm2 "$out"); e=$(val illuminance_lux "$out")
  ed=$(val direct_lux "$out"); eb=$(val bounced_lux "$out")
  close "$pix" "$cac" && ok || bad "pixel $px: per-pixel $pix vs cache-only $cac cd/m2"
  close "$pix" "$mea" && ok || bad "pixel $px: render $pix vs measure $mea cd/m2"
  awk -v e="$e" -v d="$ed" -v b="$eb" 'BEGIN { x = d + b - e; if (x < 0) x = -x; exit !(d > 0 && b > 0 && x <= 1e-4 * e) }' \
    && ok || bad "pixel $px: direct $ed + bounced $eb != illuminance $e"
done
it_done
