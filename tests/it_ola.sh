# luxpaint push to DMX through OLA, end to end: olad started here (tests/ola_lib.sh: an
# unprivileged user, only its Dummy plugin enabled, nothing on the network), the Dummy
# output port patched to universe 1, the look pushed, and universe 1 read back through
# olad's HTTP API: every slot equals the dimmer law applied to the level, worked out here
# independently (8-bit round(255 c), 16-bit round(65535 c) as coarse/fine, c = level for
# linear and sqrt(level) for square), unpatched slots untouched. Universe 2 (no output
# port) is exit 3 naming it and its luminaire while universe 1 is still sent; a fade read
# from olad while it runs moves monotonically in about one step per tick; Ctrl-C stops it
# after the frame in flight, which the universe keeps; Modbus and DMX
# luminaires of one venue each go to their own output in one push, fading in step; no olad is exit 3
# naming the universes; a luminaire patched to both a register and an address is refused
# naming it.
. "$LUX_ROOT/tests/lib.sh"
. "$LUX_ROOT/tools/ola_dummy.sh"
T=$LUX_TMP/it_ola.$$
mkdir -p "$T"
. "$LUX_ROOT/tests/room.sh"
write_room "$T" 4 3 4 0.3 0.6
cat >"$T/venue.ini" <<'EOV'
[venue]
name = dmxroom
model = room.obj
[bake]
spacing = 0.6
rays = 8
bounces = 0
[luminaire A]
type = lambertian
position = 1, 2.9, 1
intensity = 500
universe = 1
address = 1
[luminaire B]
type = lambertian
position = 2, 2.9, 1
intensity = 500
universe = 1
address = 10
address_fine = 11
curve = square
[luminaire C]
type = lambertian
position = 3, 2.9, 1
intensity = 500
universe = 1
address = 512
curve = square
[luminaire D]
type = lambertian
position = 1, 2.9, 3
intensity = 500
universe = 2
address = 1
[luminaire M]
type = lambertian
position = 3, 2.9, 3
intensity = 500
unit_id = 1
register = 3
EOV
if ! "$LUXBAKE" "$T/venue.ini" -o "$T/venue.lpv" >"$T/bake.log" 2>&1; then
  bad "bake failed: $(cat "$T/bake.log")"; it_done; exit
fi
printf '[look]\nA = 0.5\nB = 0.3\nC = 0.77\nD = 0.4\nM = 0.25\n' >"$T/look1.ini"
printf '[look]\nA = 1\nB = 0.9\nC = 0.1\nD = 0.4\nM = 0.25\n' >"$T/look2.ini"

# no olad at all: exit 3, every universe named with its luminaires
nop=$(free_port)
expect_exit 3 $LUXPAINT push "$T/look1.ini" --venue "$T/venue.lpv" --to "ola://127.0.0.1:$nop/1,2"
expect_grep "not sent: universe 1 \(olad not reachable.*\): A, B, C" "$out"
expect_grep "not sent: universe 2 \(olad not reachable.*\): D" "$out"

# both a register and an address: refused naming the luminaire (venue and PATCH.ini)
sed 's/^register = 3$/register = 3\nuniverse = 1\naddress = 40/' "$T/venue.ini" >"$T/both.ini"
expect_exit 2 "$LUXBAKE" "$T/both.ini" -o "$T/both.lpv"
expect_grep "luminaire M: patched to both a Modbus register and a DMX address" "$out"
printf '[luminaire A]\nregister = 7\nuniverse = 1\naddress = 2\n' >"$T/both_patch.ini"
expect_exit 2 $LUXPAINT push "$T/look1.ini" --venue "$T/venue.lpv" --to "ola:1" --patch "$T/both_patch.ini"
expect_grep "both_patch.ini:[0-9]+: luminaire A: patched to both" "$out"

if ! ola_start; then
  skip it_ola "$ola_why"; it_done; exit
fi
trap 'ola_stop' EXIT
ola_patch_dummy 1 && ok || bad "could not patch the Dummy port to universe 1"
OLA="ola://127.0.0.1:$ola_rpc"

# law LEVEL CURVE BITS: the value by hand (python: an independent rounding, half up)
law() {
  python3 -c "import math, sys
l, curve, bits = float(sys.argv[1]), sys.argv[2], int(sys.argv[3])
c = l if curve == 'linear' else math.sqrt(l)
print(int(math.floor(c * ((1 << bits) - 1) + 0.5)))" "$@"
}
slot() { printf '%s' "$dmx" | cut -d, -f"$1"; }
check_look() { # A B C levels
  ola_get 1
  a=$(law "$1" linear 8); b=$(law "$2" square 16); c=$(law "$3" square 8)
  [ "$(slot 1)" = "$a" ] && ok || bad "slot 1 = $(slot 1), expected $a"
  [ "$(slot 10)" = "$((b >> 8))" ] && ok || bad "slot 10 = $(slot 10), expected $((b >> 8))"
  [ "$(slot 11)" = "$((b & 255))" ] && ok || bad "slot 11 = $(slot 11), expected $((b & 255))"
  [ "$(slot 512)" = "$c" ] && ok || bad "slot 512 = $(slot 512), expected $c"
  [ "$(slot 2)$(slot 12)$(slot 300)" = "000" ] && ok || bad "unpatched slots changed: $dmx"
}

# universe 1 only: exit 0, read back equal to the laws
expect_exit 0 $LUXPAINT push "$T/look1.ini" --venue "$T/venue.lpv" --to "$OLA/1"
expect_grep '^dmx_sent_universes 1$' "$out"
expect_grep '^dmx_luminaires 3$' "$out"
check_look 0.5 0.3 0.77

# universes 1 and 2, 2 without an output port: 1 is sent, 2 is exit 3 with D named
expect_exit 3 $LUXPAINT push "$T/look2.ini" --venue "$T/venue.lpv" --to "$OLA/1,2" --hold 0.2
expect_grep "not sent: universe 2 \(no output port patched in olad\): D" "$out"
expect_grep '^dmx_frames_held 5$' "$out"
check_look 1 0.9 0.1

# a fade from look2 to look1 over 2 s at 25 Hz, read from olad while it runs
python3 - "$ola_http" "$T/samples" <<'PY' &
import json, sys, time, urllib.request
url = "http://127.0.0.1:%s/get_dmx?u=1" % sys.argv[1]
out = open(sys.argv[2], "w")
end = time.time() + 4.0
while time.time() < end:
    d = json.load(urllib.request.urlopen(url))["dmx"]
    d += [0] * (512 - len(d))
    out.write("%.4f %d %d %d\n" % (time.time(), d[0], d[9] * 256 + d[10], d[511]))
out.close()
PY
poller=$!
sleep 0.5
expect_exit 0 $LUXPAINT push "$T/look1.ini" --venue "$T/venue.lpv" --to "$OLA/1" --fade 2 --tick 25
expect_grep '^dmx_frames 50$' "$out"
expect_grep '^dmx_start_read 1$' "$out"
wait "$poller"
check_look 0.5 0.3 0.77
# A falls 255 -> 128, B falls, C rises: never backwards, and in about one step per frame
python3 - "$T/samples" <<'PY' && ok || bad "fade read from olad: $(tail -n 3 "$T/samples")"
import sys
rows = [list(map(float, l.split())) for l in open(sys.argv[1])]
for col, sign in ((1, -1), (2, -1), (3, 1)):
    v = [r[col] for r in rows]
    if any(sign * (b - a) < 0 for a, b in zip(v, v[1:])):
        sys.exit("column %d not monotone" % col)
a = [r[1] for r in rows]
moving = [r for r, x, y in zip(rows[1:], a, a[1:]) if x != y]
steps = len(set(a)) - 1
span = moving[-1][0] - moving[0][0] if len(moving) > 1 else 0
print("samples %d, distinct steps %d over %.2f s" % (len(rows), steps, span))
# 50 frames in 2 s: the poller sees most of them (it may miss some on a busy machine)
if not (20 <= steps <= 51 and 1.2 <= span <= 2.6):
    sys.exit("steps %d span %.2f" % (steps, span))
PY

# Ctrl-C during a fade (look1 -> look2, A 128 -> 255): exit 3 saying so, and the universe
# holds the frame in flight: A strictly between where it started and the target
$LUXPAINT push "$T/look2.ini" --venue "$T/venue.lpv" --to "$OLA/1" --fade 4 >"$T/int.out" 2>&1 &
pp=$!
sleep 1.5
kill -INT "$pp"
wait "$pp"; rc=$?
[ "$rc" -eq 3 ] && ok || bad "interrupted push exited $rc: $(cat "$T/int.out")"
expect_grep "interrupted after frame [0-9]+ of 100" "$(cat "$T/int.out")"
ola_get 1
[ "$(slot 1)" -gt 128 ] && [ "$(slot 1)" -lt 255 ] && ok ||
  bad "after Ctrl-C slot 1 = $(slot 1), expected a frame between 128 and 255"
expect_exit 0 $LUXPAINT push "$T/look1.ini" --venue "$T/venue.lpv" --to "$OLA/1"

# Modbus and DMX in one push: each luminaire to its own output
if command -v mbpoll >/dev/null 2>&1; then
  : >"$T/rack.log"
  $LUXPAINT rack --listen 127.0.0.1:0 --unit 1 --registers 8 >"$T/rack.log" 2>&1 &
  rack=$!; port=""; i=0
  while [ -z "$port" ] && [ $i -lt 300 ]; do
    port=$(sed -n 's/^listening on tcp:\/\/127\.0\.0\.1:\([0-9][0-9]*\)$/\1/p' "$T/rack.log")
    sleep 0.1; i=$((i + 1))
  done
  # a fade: the DMX frames go out in step with the rack's, 25 of each
  expect_exit 0 $LUXPAINT push "$T/look2.ini" --venue "$T/venue.lpv" --to "tcp://127.0.0.1:$port" \
    --to "$OLA/1" --fade 1 --tick 25
  expect_grep '^confirmed 1$' "$out"
  expect_grep '^frames 25$' "$out"
  expect_grep '^dmx_frames 25$' "$out"
  expect_grep '^dmx_sent_universes 1$' "$out"
  val=$(timeout 20 mbpoll -m tcp -p "$port" -1 -0 -a 1 -r 3 -c 1 127.0.0.1 2>&1 |
        sed -n 's/^\[3\]:[[:space:]]*\([0-9]*\)$/\1/p')
  [ "$val" = 2500 ] && ok || bad "register 3 = '$val', expected 2500 (0.25 x 10000)"
  check_look 1 0.9 0.1
  kill -TERM "$rack"; wait "$rack" 2>/dev/null
else
  skip it_ola_mixed "mbpoll is not installed (tools/deps.sh host installs it)"
fi
ola_stop
trap - EXIT
it_done
